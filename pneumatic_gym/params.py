"""Physical parameters of the actuator, in SI, with validation and the ``paper`` preset.

Every field carries its unit, its valid range and a one-line meaning in ``PARAMETER_TABLE``
(a test ties the table of docs/parameters.md to it). Every edge of every range simulates the paper's runs
without a numerical fault (tests/test_range_edges.py); edges that could not were pulled in:
bore <= 0.3 m, dead volumes >= 1e-8 m^3, F_c >= 0.05 N, laminar_pressure_ratio <= 0.9999,
p_atm >= 1e4 Pa (below about 1 kPa the resistive pipe passes no flow into a chamber at p_atm:
its attenuation falls to 0 with the gas density, so a valve that opens fills nothing).
:meth:`ActuatorParams.paper` loads the calibrated preset from ``data/paper_preset.json``, where every value records whether it is *sourced*
(datasheet, paper or physics), *derived* (follows from the paper's results) or
*calibrated* (fitted by ``studies/calibrate.py`` inside the ranges of docs/model.md#parameter-ranges).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from importlib import resources
from typing import Any

import numpy as np

from . import layout as L

_INF = math.inf
STOP_STIFFNESS_MIN_N_PER_M = 1e4
"""Softest compliant end stop [N/m]: about a soft rubber pad (E = 2 MPa, 3 mm thick) on the
piston face of a 10 mm bore, 3e4 N/m. Below it the stop is no longer a small penetration: the
paper preset's full pressure force (p_sup A_1 = 55 N) would push the piston 5.5 mm into it, the
rod-side dead volume's whole length V_02 / A_2 (docs/parameters.md#end-stops)."""


@dataclass(frozen=True)
class _Spec:
    unit: str
    lo: float
    hi: float
    lo_open: bool  # True: value must be > lo; False: >= lo
    meaning: str


def _spec(name: str) -> _Spec:
    return ActuatorParams.__dataclass_fields__[name].metadata["spec"]


def _f(default: float, unit: str, lo: float, hi: float, meaning: str, lo_open: bool = False):
    return dataclasses.field(default=default, metadata={"spec": _Spec(unit, lo, hi, lo_open, meaning)})


@dataclass(frozen=True)
class ActuatorParams:
    """All physical parameters of cylinder, valves, pipes and load (SI units).

    Immutable: use :meth:`replace` for changes. Defaults are the ``paper`` preset's
    sourced values and plausible mid-range guesses; use :meth:`paper` for the calibrated set.
    """

    # gas and surroundings
    gas_constant_j_per_kg_k: float = _f(287.05, "J/(kg K)", 0.0, _INF, "specific gas constant R of air", True)
    heat_capacity_ratio: float = _f(1.4, "-", 1.0, 2.0, "ratio of specific heats gamma", True)
    air_viscosity_pa_s: float = _f(1.81e-5, "Pa s", 0.0, 1e-3, "dynamic viscosity of air mu", True)
    ambient_pressure_pa: float = _f(101325.0, "Pa", 1e4, 1e6, "ambient (exhaust) pressure p_atm")
    ambient_temperature_k: float = _f(293.15, "K", 150.0, 500.0, "ambient and wall temperature T_a")
    supply_pressure_pa: float = _f(701325.0, "Pa", 1e4, 5e6, "absolute supply pressure p_sup (> p_atm)", True)
    supply_temperature_k: float = _f(293.15, "K", 150.0, 500.0, "supply air temperature T_sup")
    # cylinder
    bore_diameter_m: float = _f(0.010, "m", 0.0, 0.3, "piston (bore) diameter D", True)
    rod_diameter_m: float = _f(0.004, "m", 0.0, 0.25, "rod diameter d (< D)", True)
    stroke_m: float = _f(0.15, "m", 0.0, 10.0, "stroke L_r; x runs from -L_r/2 to +L_r/2", True)
    dead_volume_1_m3: float = _f(1e-6, "m^3", 1e-8, 1e-2, "dead volume of chamber 1 at x = -L_r/2")
    dead_volume_2_m3: float = _f(1e-6, "m^3", 1e-8, 1e-2, "dead volume of chamber 2 at x = +L_r/2")
    # >= 1 g, the piston and rod of the smallest miniature cylinders: a lighter one (56 ng at the
    # old open edge) drives the chambers out of range within a step, a plant no rig has
    piston_mass_kg: float = _f(0.1, "kg", 1e-3, 1e3, "moving mass of piston and rod M_p (>= 1 g)")
    load_mass_kg: float = _f(0.0, "kg", 0.0, 1e4, "load mass M_l")
    inclination_rad: float = _f(
        0.0, "rad", -math.pi / 2, math.pi / 2, "inclination phi; +pi/2 = rod up, gravity opposes +x"
    )
    gravity_m_per_s2: float = _f(9.80665, "m/s^2", 0.0, 100.0, "gravitational acceleration g")
    heat_transfer_diameter_m: float = _f(0.010, "m", 0.0, 1.0, "diameter d_a of the heat-exchanging wall")
    heat_transfer_coeff_w_per_m2_k: float = _f(30.0, "W/(m^2 K)", 0.0, 1e4, "lambda_0 at (p_atm, T_sup); 0 = adiabatic")
    # LuGre friction
    bristle_stiffness_n_per_m: float = _f(3e5, "N/m", 0.0, 1e9, "LuGre sigma_0", True)
    bristle_damping_n_s_per_m: float = _f(100.0, "N s/m", 0.0, 1e6, "LuGre sigma_1")
    viscous_friction_n_s_per_m: float = _f(5.0, "N s/m", 0.0, 1e6, "LuGre sigma_2")
    coulomb_friction_n: float = _f(1.0, "N", 0.05, 1e5, "Coulomb friction F_c")
    static_friction_n: float = _f(1.3, "N", 0.05, 1e5, "static (breakaway) friction F_s >= F_c")
    stribeck_velocity_m_per_s: float = _f(0.01, "m/s", 0.0, 10.0, "Stribeck velocity v_s", True)
    # leakage
    leak_discharge_coeff: float = _f(1.0, "-", 0.0, 1.0, "discharge coefficient c_dl of both seals")
    piston_seal_leak_area_m2: float = _f(
        1e-8, "m^2", 0.0, 1e-4, "piston-seal leak area A_l (chamber 1 <-> 2); 0 = none"
    )
    rod_seal_leak_area_m2: float = _f(2e-9, "m^2", 0.0, 1e-4, "rod-seal leak area (chamber 2 <-> ambient); 0 = none")
    # valves (one proportional 3-way valve per chamber)
    port_radius_m: float = _f(0.8e-3, "m", 0.0, 0.1, "valve port radius R_h", True)
    spool_half_width_m: float = _f(0.9e-3, "m", 0.0, 0.1, "spool land half-width p_w (>= R_h: overlap)", True)
    port_count: float = _f(14.0, "-", 0.0, 1000.0, "number of radial ports per metering edge", True)
    inlet_discharge_coeff: float = _f(0.05, "-", 0.0, 1.0, "discharge coefficient c_d, supply -> chamber")
    exhaust_discharge_coeff: float = _f(0.05, "-", 0.0, 1.0, "discharge coefficient c_d, chamber -> exhaust")
    spool_mass_kg: float = _f(0.01, "kg", 0.0, 10.0, "spool mass M_s", True)
    spool_damping_n_s_per_m: float = _f(8.0, "N s/m", 0.0, 1e6, "spool viscous damping c_s")
    spool_spring_n_per_m: float = _f(4e3, "N/m", 0.0, 1e8, "stiffness k_s of each of the two centring springs", True)
    solenoid_gain_n_per_a: float = _f(27.2, "N/A", 0.0, 1e5, "solenoid force constant K_sol")
    spool_travel_m: float = _f(2.0e-3, "m", 0.0, 0.1, "mechanical spool travel limit |x_s| <=", True)
    # pipes (R&H resistive-pipe model)
    tube_length_m: float = _f(0.5, "m", 0.0, 20.0, "valve-to-chamber tube length L_t; 0 = no pipe")
    tube_diameter_m: float = _f(4e-3, "m", 0.0, 0.1, "tube inner diameter D_t", True)
    tube_roughness_m: float = _f(1.5e-6, "m", 0.0, 1e-3, "tube wall roughness e_r")
    tube_volume_in_chamber: float = _f(
        0.0, "-", 0.0, 1.0, "1: add the tube's volume to each dead volume; 0: pipe carries no volume (R&H)"
    )
    # numerics of the orifice model
    laminar_pressure_ratio: float = _f(
        0.999, "-", 0.9, 0.9999, "p_d/p_u above which orifice flow is linear in dp (ISO 6358 style)"
    )
    # compliant environment for force control (0 stiffness = none)
    contact_position_m: float = _f(0.0, "m", -10.0, 10.0, "rod position where the environment is touched")
    contact_stiffness_n_per_m: float = _f(0.0, "N/m", 0.0, 1e8, "environment stiffness; 0 = no environment")
    contact_damping_n_s_per_m: float = _f(0.0, "N s/m", 0.0, 1e6, "environment damping")
    # valve options (docs/model.md#valve-options); the defaults reproduce version 0.1 exactly
    valve_flow_model: float = _f(
        0.0, "-", 0.0, 1.0, "valve flow form: 0 = c_d x port area (paper), 1 = ISO 6358 sonic conductance C and b"
    )
    # C of the default c_d = 0.05 x full port area 14 pi (0.8 mm)^2 by physics.orifice.iso6358_from_orifice
    # (2.8035357e-09 m^3/(s Pa) = 0.28 dm^3/(s bar)): the same choked flow as the c_d form
    inlet_sonic_conductance_m3_per_s_pa: float = _f(
        2.8035e-09, "m^3/(s Pa)", 0.0, 1e-7, "ISO 6358 sonic conductance C, supply -> chamber, fully open"
    )
    inlet_critical_pressure_ratio: float = _f(
        0.528, "-", 0.0, 0.99, "ISO 6358 critical pressure ratio b, supply -> chamber (< laminar_pressure_ratio)"
    )
    exhaust_sonic_conductance_m3_per_s_pa: float = _f(
        2.8035e-09, "m^3/(s Pa)", 0.0, 1e-7, "ISO 6358 sonic conductance C, chamber -> exhaust, fully open"
    )
    exhaust_critical_pressure_ratio: float = _f(
        0.528, "-", 0.0, 0.99, "ISO 6358 critical pressure ratio b, chamber -> exhaust (< laminar_pressure_ratio)"
    )
    spool_offset_m: float = _f(
        0.0, "m", -0.1, 0.1, "spool rest position x_off at zero current, within +- spool_travel_m; 0 = centred"
    )
    solenoid_hysteresis_a: float = _f(
        0.0, "A", 0.0, 10.0, "width w of the play (backlash) hysteresis on the coil current; 0 = none"
    )
    coil_time_constant_s: float = _f(
        0.0, "s", 0.0, 1.0, "first-order lag of the coil current behind the commanded current; 0 = none"
    )
    # tube option (docs/model.md#a-tube-that-holds-air); the default is version 0.1's pipe
    tube_model: float = _f(
        0.0, "-", 0.0, 1.0, "0: resistive pipe, delay + attenuation (paper); 1: transmission line that holds air"
    )
    # compliant end stops (docs/model.md#rod-and-hard-stops); the default is version 0.1's rigid stop
    stop_stiffness_n_per_m: float = _f(
        0.0,
        "N/m",
        0.0,
        1e8,
        f"end-stop (bumper) stiffness k_hs beyond +-L_r/2; 0 = rigid, inelastic stops; else >= {STOP_STIFFNESS_MIN_N_PER_M:g}",
    )
    stop_damping_n_s_per_m: float = _f(
        0.0,
        "N s/m",
        0.0,
        1e6,
        "end-stop damping c_hs (Kelvin-Voigt, pushes but never pulls); needs stop_stiffness_n_per_m > 0",
    )

    def __post_init__(self) -> None:
        for f in fields(self):
            spec: _Spec = f.metadata["spec"]
            val = getattr(self, f.name)
            if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)):
                raise TypeError(f"{f.name} must be a real number, got {type(val).__name__}")
            val = float(val)
            object.__setattr__(self, f.name, val)  # ints -> float so numba compiles one version
            below = val <= spec.lo if spec.lo_open else val < spec.lo
            if not math.isfinite(val) or below or val > spec.hi:
                lo_br = "(" if spec.lo_open else "["
                raise ValueError(
                    f"{f.name} = {val!r} is out of range: valid {lo_br}{spec.lo:g}, {spec.hi:g}] {spec.unit}"
                )
        self._check_physical_rules()
        self._check_option_rules()

    def _check_physical_rules(self) -> None:
        """Cross-field rules of the geometry, friction, pressures and stops (ValueError naming both fields)."""
        if self.rod_diameter_m >= self.bore_diameter_m:
            raise ValueError(
                f"rod_diameter_m = {self.rod_diameter_m:g} must be < bore_diameter_m = {self.bore_diameter_m:g}"
            )
        if self.static_friction_n < self.coulomb_friction_n:
            raise ValueError(
                f"static_friction_n = {self.static_friction_n:g} must be >= coulomb_friction_n = {self.coulomb_friction_n:g}"
            )
        if self.spool_half_width_m < self.port_radius_m:
            raise ValueError(
                f"spool_half_width_m = {self.spool_half_width_m:g} must be >= port_radius_m = {self.port_radius_m:g} "
                "(an underlapped valve is not modelled)"
            )
        if self.supply_pressure_pa <= self.ambient_pressure_pa:
            raise ValueError(
                f"supply_pressure_pa = {self.supply_pressure_pa:g} must be > ambient_pressure_pa = {self.ambient_pressure_pa:g}"
            )
        k_hs = self.stop_stiffness_n_per_m
        if 0.0 < k_hs < STOP_STIFFNESS_MIN_N_PER_M:
            raise ValueError(
                f"stop_stiffness_n_per_m = {k_hs!r} is out of range: valid 0 (rigid stops) or "
                f"[{STOP_STIFFNESS_MIN_N_PER_M:g}, {_spec('stop_stiffness_n_per_m').hi:g}] N/m"
            )
        if k_hs == 0.0 and self.stop_damping_n_s_per_m != 0.0:
            raise ValueError(
                f"stop_damping_n_s_per_m = {self.stop_damping_n_s_per_m:g} needs stop_stiffness_n_per_m > 0: "
                "a rigid stop (stop_stiffness_n_per_m = 0) is inelastic and has no damping"
            )

    def _check_option_rules(self) -> None:
        """The model switches: each 0 or 1, and the combinations that are modelled."""
        if self.tube_volume_in_chamber not in (0.0, 1.0):
            raise ValueError(f"tube_volume_in_chamber = {self.tube_volume_in_chamber:g} must be 0 or 1")
        if self.valve_flow_model not in (0.0, 1.0):
            raise ValueError(f"valve_flow_model = {self.valve_flow_model:g} must be 0 (c_d x area) or 1 (ISO 6358)")
        for name in ("inlet_critical_pressure_ratio", "exhaust_critical_pressure_ratio"):
            if getattr(self, name) >= self.laminar_pressure_ratio:
                raise ValueError(
                    f"{name} = {getattr(self, name):g} must be < laminar_pressure_ratio = {self.laminar_pressure_ratio:g}"
                )
        if abs(self.spool_offset_m) > self.spool_travel_m:
            raise ValueError(
                f"spool_offset_m = {self.spool_offset_m:g} must lie within the spool travel +-{self.spool_travel_m:g} m"
            )
        if self.tube_model not in (0.0, 1.0):
            raise ValueError(f"tube_model = {self.tube_model:g} must be 0 (resistive pipe) or 1 (transmission line)")
        if self.tube_model == 1.0 and self.tube_volume_in_chamber == 1.0:
            raise ValueError(
                "tube_volume_in_chamber = 1 with tube_model = 1 would count the tube's air twice: "
                "the transmission line holds it; set tube_volume_in_chamber = 0"
            )

    # ------------------------------------------------------------------ API
    @classmethod
    def paper(cls) -> ActuatorParams:
        """The calibrated preset reproducing the paper's simulations (see ``provenance()``)."""
        return cls.preset("paper")

    @classmethod
    def rig(cls) -> ActuatorParams:
        """The rig-physics preset: the paper's cylinder, load and valve geometry with physically
        plausible rig physics on (passive LuGre, ISO 6358 valves, a tube that holds air, coil lag,
        solenoid hysteresis, spool offset); docs/results.md#rig-suite cites each value."""
        return cls.preset("rig")

    @classmethod
    def rig2(cls) -> ActuatorParams:
        """The rig v2 preset: :meth:`rig` with compliant end stops (a polyurethane bumper,
        k_hs = 5e5 N/m, c_hs = 60 N s/m); docs/parameters.md#end-stops gives the sources."""
        return cls.preset("rig2")

    @staticmethod
    def provenance(preset: str = "paper") -> dict[str, dict[str, Any]]:
        """``{field: {"value", "source", "note"}}`` of a preset; source is sourced/derived/calibrated/assumed."""
        return load_preset(preset)

    def replace(self, **changes: float) -> ActuatorParams:
        """A copy with ``changes`` applied (validated); unknown names raise ``TypeError``."""
        unknown = set(changes) - set(self.field_names())
        if unknown:
            raise TypeError(f"unknown ActuatorParams field(s): {sorted(unknown)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, float]:
        """Flat ``{field: float}`` in SI units."""
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ActuatorParams:
        """Inverse of :meth:`to_dict`: ``{field: value}`` in SI units, validated.

        * Values must be real numbers: a string (``"0.5"``), a bool or ``None`` is a
          ``TypeError`` naming the field; nothing is converted silently.
        * Missing fields: the mapping may name the preset it derives from,
          ``{"preset": "paper", "stroke_m": 0.2}``, and every field it leaves out takes that
          preset's value. Without ``"preset"``, every field of version 0.1 must be present (a
          ``ValueError`` lists the missing ones): the class defaults are not the calibrated
          preset (``stroke_m`` 0.15 against the paper's 0.194), so filling them in would change
          the plant silently. A missing *option* field (``layout.NP_V1`` onwards) takes its
          default, which switches the option off, so a mapping written before the option
          existed keeps its meaning.
        * Unknown names are a ``TypeError``.
        """
        if not isinstance(d, Mapping):
            raise TypeError(f"expected a mapping {{field: value}}, got {type(d).__name__}")
        values = dict(d)
        preset = values.pop(PRESET_KEY, None)
        unknown = set(values) - set(cls.field_names())
        if unknown:
            raise TypeError(f"unknown ActuatorParams field(s): {sorted(unknown)}")
        for name, val in values.items():
            if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)):
                raise TypeError(f"{name} must be a real number, got {type(val).__name__} {val!r}")
        if preset is not None:
            return cls.preset(preset).replace(**values)
        missing = [n for n in cls.field_names()[: L.NP_V1] if n not in values]
        if missing:
            raise ValueError(
                f"missing ActuatorParams field(s) {missing}: give every field, or name the preset the "
                f'values derive from, e.g. {{"{PRESET_KEY}": "paper", ...}}, to take the missing ones from it'
            )
        return cls(**values)

    @classmethod
    def preset(cls, name: str) -> ActuatorParams:
        """A named preset (``data/<name>_preset.json``; ``"paper"`` is :meth:`paper`)."""
        if not isinstance(name, str) or name not in preset_names():
            raise ValueError(f"{PRESET_KEY} = {name!r}: unknown preset; valid {list(preset_names())}")
        return cls(**{k: v["value"] for k, v in load_preset(name).items()})

    def save(self, path) -> None:
        """Write :meth:`to_dict` as JSON to ``path`` (a flat ``{field: value}`` object, SI, every field)."""
        from .atomic import atomic_write_text

        atomic_write_text(path, json.dumps(self.to_dict(), indent=1) + "\n")

    @classmethod
    def load(cls, path) -> ActuatorParams:
        """Read a JSON object ``{field: value}``, validated by the rules of :meth:`from_dict`.

        A file written by :meth:`save` holds every field and loads as it is. A hand-written
        file names the preset it derives from (``{"preset": "paper", "stroke_m": 0.2}``) or
        gives every field; JSON strings and booleans where a number belongs are a
        ``TypeError`` naming the field (and the file).
        """
        from pathlib import Path

        d = json.loads(Path(path).read_text())
        if not isinstance(d, dict):
            raise ValueError(f"{path}: expected a JSON object {{field: value}}, got {type(d).__name__}")
        try:
            return cls.from_dict(d)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"{path}: {exc}") from None

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def pack(self) -> np.ndarray:
        """float64[NP] in the order of :mod:`pneumatic_gym.layout` (``K_*`` indices)."""
        return np.array([getattr(self, n) for n in self.field_names()], dtype=np.float64)

    # derived quantities, SI -------------------------------------------------
    @property
    def area_cap_m2(self) -> float:
        """A_1 = pi D^2 / 4."""
        return math.pi * self.bore_diameter_m**2 / 4

    @property
    def area_rod_m2(self) -> float:
        """A_r = pi d^2 / 4."""
        return math.pi * self.rod_diameter_m**2 / 4

    @property
    def area_annulus_m2(self) -> float:
        """A_2 = A_1 - A_r."""
        return self.area_cap_m2 - self.area_rod_m2

    @property
    def moving_mass_kg(self) -> float:
        """M = M_p + M_l."""
        return self.piston_mass_kg + self.load_mass_kg

    @property
    def pipe_delay_s(self) -> float:
        """Transport delay L_t / c with c = sqrt(gamma R T_sup)."""
        c = math.sqrt(self.heat_capacity_ratio * self.gas_constant_j_per_kg_k * self.supply_temperature_k)
        return self.tube_length_m / c


PARAMETER_TABLE: dict[str, _Spec] = {f.name: f.metadata["spec"] for f in fields(ActuatorParams)}
"""``{field: spec}`` with unit, valid range and meaning of every parameter."""

ISO_CONDUCTANCE_OF: dict[str, str] = {
    "inlet_discharge_coeff": "inlet_sonic_conductance_m3_per_s_pa",
    "exhaust_discharge_coeff": "exhaust_sonic_conductance_m3_per_s_pa",
}
"""With ISO 6358 valves (``valve_flow_model = 1``) the sonic conductance C of a path takes the
place of its discharge coefficient: the env's c_d factor scales C, a fit fits C, and the
cascade's inversion maps C back to a c_d of the same choked flow."""

assert len(PARAMETER_TABLE) == L.NP, "layout.NP out of step with ActuatorParams"

_SOURCES = ("sourced", "derived", "calibrated", "assumed")
PRESET_KEY = "preset"
"""The key of a parameter mapping or file that names the preset its missing fields come from."""


def preset_names() -> tuple[str, ...]:
    """The shipped presets (``data/<name>_preset.json``)."""
    suffix = "_preset.json"
    files = resources.files("pneumatic_gym").joinpath("data").iterdir()
    return tuple(sorted(f.name[: -len(suffix)] for f in files if f.name.endswith(suffix)))


def load_preset(name: str) -> dict[str, dict[str, Any]]:
    """Read ``data/<name>_preset.json`` and check it covers every field with a known source.

    A preset file may name the preset it derives from (top-level ``"preset": "rig"``): its
    ``parameters`` then hold only the fields it changes, and every other field is that preset's."""
    text = resources.files("pneumatic_gym").joinpath(f"data/{name}_preset.json").read_text()
    data = json.loads(text)
    raw = data["parameters"]
    if PRESET_KEY in data:
        raw = {**load_preset(data[PRESET_KEY]), **raw}
    missing = set(ActuatorParams.field_names()) - set(raw)
    if missing:
        raise ValueError(f"preset {name!r} lacks fields {sorted(missing)}")
    for k, v in raw.items():
        if v.get("source") not in _SOURCES:
            raise ValueError(f"preset {name!r}: field {k} has source {v.get('source')!r}, expected one of {_SOURCES}")
    return raw


def pack_batch(params: list[ActuatorParams] | tuple[ActuatorParams, ...]) -> np.ndarray:
    """float64[N, NP] for the batched kernels."""
    return np.stack([p.pack() for p in params])
