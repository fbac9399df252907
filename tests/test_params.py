"""ActuatorParams: validation, immutability, round trips, provenance, packing order."""

import dataclasses
import json
import math

import pytest

from pneumatic_gym import PARAMETER_TABLE, ActuatorParams
from pneumatic_gym import layout as L
from tools.doctables import DOCS, block, parameter_table_markdown


@pytest.mark.parametrize(
    "field,value",
    [
        ("piston_mass_kg", -0.1),
        ("dead_volume_1_m3", 0.0),
        ("bore_diameter_m", float("nan")),
        ("load_mass_kg", -1.0),
        ("supply_pressure_pa", 0.0),
        ("inclination_rad", 2.0),
        ("stop_stiffness_n_per_m", -1.0),
        ("stop_stiffness_n_per_m", 1e9),
        ("stop_damping_n_s_per_m", -1.0),
    ],
)
def test_out_of_range_names_field_and_range(field, value):
    with pytest.raises(ValueError, match=rf"{field} = .* valid [\[(]"):
        ActuatorParams().replace(**{field: value})


@pytest.mark.parametrize(
    "changes,match",
    [
        (dict(rod_diameter_m=0.01), "rod_diameter_m"),
        (dict(static_friction_n=0.5, coulomb_friction_n=1.0), "static_friction_n"),
        (dict(spool_half_width_m=0.5e-3), "spool_half_width_m"),
        (dict(supply_pressure_pa=9e4), "supply_pressure_pa"),
        (dict(stop_damping_n_s_per_m=10.0), "stop_damping_n_s_per_m .* needs stop_stiffness_n_per_m > 0"),
    ],
)
def test_cross_field_rules(changes, match):
    with pytest.raises(ValueError, match=match):
        ActuatorParams().replace(**changes)


@pytest.mark.parametrize("k", [1.0, 9999.0])
def test_a_compliant_stop_softer_than_a_bumper_is_refused_naming_the_range(k):
    """Between 0 (rigid) and 1e4 N/m the stop is no small penetration (docs/parameters.md#end-stops)."""
    with pytest.raises(
        ValueError, match=r"stop_stiffness_n_per_m = .* valid 0 \(rigid stops\) or \[10000, 1e\+08\] N/m"
    ):
        ActuatorParams().replace(stop_stiffness_n_per_m=k)
    assert (
        ActuatorParams().replace(stop_stiffness_n_per_m=1e4, stop_damping_n_s_per_m=5.0).stop_stiffness_n_per_m == 1e4
    )


def test_type_errors():
    with pytest.raises(TypeError, match="stroke_m"):
        ActuatorParams(stroke_m="0.1")
    with pytest.raises(TypeError, match="unknown"):
        ActuatorParams().replace(bore=0.01)
    with pytest.raises(TypeError, match="unknown"):
        ActuatorParams.from_dict({"nope": 1.0})


def test_immutable_and_replace_returns_copy():
    p = ActuatorParams()
    q = p.replace(load_mass_kg=2)
    assert p.load_mass_kg == 0.0 and q.load_mass_kg == 2.0 and isinstance(q.load_mass_kg, float)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.load_mass_kg = 1.0


def test_dict_round_trip():
    p = ActuatorParams.paper()
    d = p.to_dict()
    assert all(isinstance(v, float) for v in d.values())
    assert ActuatorParams.from_dict(d) == p


def test_paper_preset_provenance_covers_every_field():
    prov = ActuatorParams.provenance()
    assert set(prov) == set(ActuatorParams.field_names())
    assert {v["source"] for v in prov.values()} <= {"sourced", "derived", "calibrated", "assumed"}
    p = ActuatorParams.paper()
    # the paper's conditions (seed, section "Simulation results")
    assert p.ambient_pressure_pa == 101325.0 and p.supply_pressure_pa == 701325.0
    assert p.ambient_temperature_k == pytest.approx(293.15)
    # rod/bore from the (i)-(l) equilibrium (docs/model.md#parameter-ranges)
    assert (p.rod_diameter_m / p.bore_diameter_m) ** 2 == pytest.approx((815707 - 701325) / (815707 - 101325), rel=2e-3)


def test_pack_order_matches_layout():
    p = ActuatorParams()
    packed = p.pack()
    assert len(packed) == L.NP
    names = {getattr(L, k): k for k in dir(L) if k.startswith("K_")}
    assert len(names) == L.NP
    for i, field in enumerate(ActuatorParams.field_names()):
        assert packed[i] == getattr(p, field)
    # spot checks of the index names against the fields they claim
    assert packed[L.K_BORE] == p.bore_diameter_m and packed[L.K_CC] == p.contact_damping_n_s_per_m
    assert packed[L.K_SIGMA0] == p.bristle_stiffness_n_per_m and packed[L.K_LT] == p.tube_length_m


def test_derived_areas():
    p = ActuatorParams()
    assert p.area_cap_m2 == pytest.approx(math.pi * 0.01**2 / 4)
    assert p.area_annulus_m2 == pytest.approx(math.pi * (0.01**2 - 0.004**2) / 4)


def test_every_field_has_si_unit_documented():
    for name, spec in PARAMETER_TABLE.items():
        assert spec.unit and spec.meaning, name


def test_docs_parameter_table_matches_code():
    page = (DOCS / "parameters.md").read_text()
    assert block(page, "params") == parameter_table_markdown(), "regenerate with: python -m tools.doctables"


# --- files: ActuatorParams.save / load ------------------------------------------------
def _write(tmp_path, obj):
    path = tmp_path / "params.json"
    path.write_text(json.dumps(obj))
    return path


def test_saved_file_loads_unchanged(tmp_path):
    p = ActuatorParams.paper().replace(stroke_m=0.2, load_mass_kg=1.5)
    p.save(tmp_path / "params.json")
    assert ActuatorParams.load(tmp_path / "params.json") == p


def test_file_of_version_0_1_loads_with_the_options_off(tmp_path):
    """A file saved before the option fields existed holds only the version-0.1 fields."""
    p = ActuatorParams.paper()
    old = {k: v for k, v in p.to_dict().items() if k in ActuatorParams.field_names()[: L.NP_V1]}
    q = ActuatorParams.load(_write(tmp_path, old))
    assert q == p and q.valve_flow_model == 0.0 and q.tube_model == 0.0


def test_missing_fields_are_an_error_naming_them(tmp_path):
    with pytest.raises(ValueError, match=r"missing ActuatorParams field\(s\) \[.*'stroke_m'.*preset"):
        ActuatorParams.load(_write(tmp_path, {}))
    d = ActuatorParams.paper().to_dict()
    del d["stroke_m"]
    with pytest.raises(ValueError, match=r"\['stroke_m'\]"):
        ActuatorParams.from_dict(d)


def test_missing_fields_come_from_the_named_preset(tmp_path):
    paper = ActuatorParams.paper()
    assert ActuatorParams.load(_write(tmp_path, {"preset": "paper"})) == paper
    q = ActuatorParams.load(_write(tmp_path, {"preset": "paper", "load_mass_kg": 2.0}))
    assert q == paper.replace(load_mass_kg=2.0)
    assert q.stroke_m == paper.stroke_m != ActuatorParams().stroke_m  # the preset's, not the class default
    with pytest.raises(ValueError, match=r"preset = 'nope': unknown preset; valid \['paper', 'rig', 'rig2'\]"):
        ActuatorParams.load(_write(tmp_path, {"preset": "nope"}))


@pytest.mark.parametrize("value", ["0.5", True, None, [0.5]])
def test_non_numbers_are_a_type_error_naming_the_field(tmp_path, value):
    path = _write(tmp_path, {"preset": "paper", "load_mass_kg": value})
    with pytest.raises(
        TypeError, match=rf"params.json: load_mass_kg must be a real number, got {type(value).__name__}"
    ):
        ActuatorParams.load(path)
    with pytest.raises(TypeError, match="load_mass_kg must be a real number"):
        ActuatorParams.from_dict({**ActuatorParams.paper().to_dict(), "load_mass_kg": value})
