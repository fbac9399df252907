"""randomization.json: domain-randomization ranges from the fit's sigmas (pneumatic_gym.identify.ranges)."""

import json
from dataclasses import asdict

import gymnasium as gym
import numpy as np
import pytest

import pneumatic_gym as pg
from pneumatic_gym.envs.randomization import RandomizationRanges
from pneumatic_gym.identify import ranges as R
from pneumatic_gym.identify.fit import FieldResult, search_box


def _field(name, value, rel_std, params=None):
    lo, hi = search_box(name, params or pg.ActuatorParams.paper())
    std = rel_std * abs(value)
    return FieldResult(name, value, value, lo, hi, std, rel_std, 0.0, "", "identifiable")


def test_small_sigma_gets_the_floor_a_large_one_a_wide_range_and_unfitted_fields_the_defaults():
    fields = [
        _field("coulomb_friction_n", 2.6, 0.001),  # 2 sigma = 0.2 %: the floor
        _field("viscous_friction_n_s_per_m", 8.0, 0.25),  # 2 sigma = 50 %: wider than the floor
        _field("piston_seal_leak_area_m2", 4e-9, 1e3),  # unconstrained: the search box
        _field("load_mass_kg", 0.25, 0.004),  # a value range around the fit
        _field("spool_damping_n_s_per_m", 46.5, 0.01),  # the env does not randomize it
    ]
    ranges, rows = R.ranges_from_fit(fields)
    by = {r.name: r for r in rows}
    assert ranges.coulomb_friction_n == pytest.approx((1 - R.FLOOR, 1 + R.FLOOR))
    assert by["coulomb_friction_n"].bound == "floor"
    assert ranges.viscous_friction_n_s_per_m == pytest.approx((0.5, 1.5))
    assert by["viscous_friction_n_s_per_m"].bound == "k sigma"
    lo, hi = search_box("piston_seal_leak_area_m2", pg.ActuatorParams.paper())
    assert ranges.piston_seal_leak_area_m2 == pytest.approx((lo / 4e-9, hi / 4e-9))
    assert by["piston_seal_leak_area_m2"].bound == "search box"
    assert ranges.load_mass_kg == pytest.approx((0.25 * (1 - R.FLOOR), 0.25 * (1 + R.FLOOR)))
    assert by["spool_damping_n_s_per_m"].range is None and "not randomized" in by["spool_damping_n_s_per_m"].rule
    default = RandomizationRanges()
    for name in ("bristle_stiffness_n_per_m", "dead_volume_1_m3", "supply_pressure_pa", "latency_steps"):
        assert getattr(ranges, name) == getattr(default, name)
    # k and the floor are settings; bad values name the setting and its valid range
    wide, _ = R.ranges_from_fit(fields, k=3.0, floor=0.1)
    assert wide.coulomb_friction_n == pytest.approx((0.9, 1.1)) and wide.viscous_friction_n_s_per_m == pytest.approx(
        (0.25, 1.75)
    )
    with pytest.raises(ValueError, match=r"randomization k = 0.0 sigmas: valid \(0, 10\]"):
        R.ranges_from_fit(fields, k=0.0)
    with pytest.raises(ValueError, match=r"randomization floor = 1.5 .*valid \[0, 1\)"):
        R.ranges_from_fit(fields, floor=1.5)


def test_a_range_is_clipped_so_every_draw_stays_valid():
    # a field at the top of its search box: the range cannot reach above it
    name = "exhaust_discharge_coeff"
    _, hi = search_box(name, pg.ActuatorParams.paper())
    ranges, rows = R.ranges_from_fit([_field(name, hi, 0.01)])
    assert ranges.exhaust_discharge_coeff == pytest.approx((1 - R.FLOOR, 1.0))
    assert rows[0].bound == "floor, clipped at the search box"
    # a zero payload with a wide sigma: no negative masses
    ranges, _ = R.ranges_from_fit([FieldResult("load_mass_kg", 0.0, 0.0, 0.0, 3.0, 0.1, np.inf, 0.0, "", "x")])
    assert ranges.load_mass_kg == pytest.approx((0.0, 0.2))


def test_json_round_trips_and_the_env_accepts_it(tmp_path):
    fitted = pg.identify.hidden_params()
    fields = [_field(n, getattr(fitted, n), 0.02) for n in ("coulomb_friction_n", "tube_length_m", "load_mass_kg")]
    ranges, _ = R.ranges_from_fit(fields)
    path = R.save(ranges, tmp_path / "randomization.json")
    assert R.load(path) == ranges
    data = json.loads(path.read_text())
    assert RandomizationRanges(**{k: tuple(v) for k, v in data.items()}) == ranges
    assert set(data) == set(asdict(ranges))
    env = gym.make("ServoPneumatic-v0", nominal_params=fitted, ranges=data)  # the JSON dict as is
    assert env.unwrapped.spec_task.ranges == ranges
    _, info = env.reset(seed=3)
    lo, hi = ranges.load_mass_kg
    assert lo <= info["params"]["load_mass_kg"] <= hi
    f = info["params"]["coulomb_friction_n"] / fitted.coulomb_friction_n
    assert ranges.coulomb_friction_n[0] <= f <= ranges.coulomb_friction_n[1]
    _, _, term, _, _ = env.step(np.zeros(2, dtype=np.float32))
    assert not term
    env.close()


@pytest.mark.parametrize(
    "content, needle",
    [
        ("{", "not valid JSON"),
        ("[1, 2]", "expected a JSON object"),
        ('{"coulomb_friction": [0.5, 1.5]}', "unknown randomization field(s) ['coulomb_friction']"),
        ('{"coulomb_friction_n": [1.5, 0.5]}', "coulomb_friction_n = (1.5, 0.5): need finite a <= b"),
        ('{"coulomb_friction_n": 0.5}', "coulomb_friction_n = 0.5: expected a pair [a, b]"),
    ],
)
def test_bad_randomization_files_name_the_file_and_the_field(tmp_path, content, needle):
    path = tmp_path / "r.json"
    path.write_text(content)
    with pytest.raises(ValueError) as exc:
        R.load(path)
    assert needle in str(exc.value) and str(path) in str(exc.value)
    with pytest.raises(FileNotFoundError, match="no such randomization file"):
        R.load(tmp_path / "missing.json")


def test_ranges_scale_the_saved_value_where_the_fit_projected_it():
    # the search coordinate of F_s fell below F_c; the saved set has F_s = F_c, which the env scales
    fc = 2.6
    saved = pg.ActuatorParams.paper().replace(coulomb_friction_n=fc, static_friction_n=fc)
    raw = _field("static_friction_n", 0.19, 50.0)  # unconstrained
    ranges, rows = R.ranges_from_fit([raw], params=saved)
    lo, hi = search_box("static_friction_n", saved)
    assert rows[0].value == fc and ranges.static_friction_n == pytest.approx((lo / fc, hi / fc))


def test_a_fitted_iso_conductance_sets_the_c_d_factor_that_the_env_applies_to_it():
    iso = pg.ActuatorParams.paper().replace(valve_flow_model=1.0)
    c = "inlet_sonic_conductance_m3_per_s_pa"
    fitted = _field(c, iso.inlet_sonic_conductance_m3_per_s_pa, 0.25, iso)  # 2 sigma = 50 %
    ranges, rows = R.ranges_from_fit([fitted], params=iso)
    assert ranges.inlet_discharge_coeff == pytest.approx((0.5, 1.5))
    assert ranges.exhaust_discharge_coeff == RandomizationRanges().exhaust_discharge_coeff  # not fitted
    assert rows[0].name == c and rows[0].rule == "scale" and "inlet_discharge_coeff" in rows[0].bound
    # the env draws C inside the fitted +-50 % (the default c_d range would give +-20 %)
    env = gym.make("ServoPneumatic-v0", nominal_params=iso, ranges=asdict(ranges))
    draws = []
    for seed in range(40):
        env.reset(seed=seed)
        draws.append(env.unwrapped.params.inlet_sonic_conductance_m3_per_s_pa)
    env.close()
    rel = np.array(draws) / iso.inlet_sonic_conductance_m3_per_s_pa
    assert rel.min() >= 0.5 - 1e-12 and rel.max() <= 1.5 + 1e-12 and rel.max() - rel.min() > 0.5
