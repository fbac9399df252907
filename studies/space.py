"""The calibrated parameters and their plausible ranges (docs/model.md#parameter-ranges), SI units.

Each entry: (ActuatorParams field, lo, hi, log-scaled search, why this range). The search
works on the unit cube; ``to_params`` maps a point of it to an ActuatorParams.
"""

from __future__ import annotations

import math

import numpy as np

import pneumatic_gym as pg

SPOOL_SPRING_N_PER_M = 4e3  # docs/model.md#parameter-ranges: k_s ~ 4e3 N/m per spring (R&H valve), not calibrated
SPOOL_MASS_KG = 0.01  # docs/model.md#parameter-ranges: M_s ~ 0.01 kg
CURRENT_A = 0.5  # the paper's command in (a)-(d)

_PORT_R = 0.8e-3  # R_h, p_w of the R&H valve (sourced): overlap 0.1 mm, full open at 1.7 mm
_PORT_W = 0.9e-3
# K_sol range: steady spool opening at 0.5 A, K_sol i / (2 k_s), from 5 % of the port
# diameter past the overlap (barely open) to fully open (p_w + R_h).
_KSOL_LO = 2 * SPOOL_SPRING_N_PER_M * (_PORT_W - _PORT_R + 0.05 * 2 * _PORT_R) / CURRENT_A
_KSOL_HI = 2 * SPOOL_SPRING_N_PER_M * (_PORT_W + _PORT_R) / CURRENT_A

SPACE: tuple[tuple[str, float, float, bool, str], ...] = (
    ("stroke_m", 0.10, 0.20, False, "docs/model.md#parameter-ranges estimate 0.10-0.2 m"),
    ("dead_volume_1_m3", 0.3e-6, 2e-6, True, "docs/model.md#parameter-ranges: 0.3-2 cm3 per side"),
    ("dead_volume_2_m3", 0.3e-6, 2e-6, True, "docs/model.md#parameter-ranges: 0.3-2 cm3 per side"),
    ("piston_mass_kg", 0.05, 0.3, True, "docs/model.md#parameter-ranges: moving mass 0.05-0.3 kg"),
    ("bristle_stiffness_n_per_m", 1e5, 1e6, True, "LuGre sigma0; >= 1e5 keeps pre-sliding < 0.1 mm"),
    ("bristle_damping_n_s_per_m", 20.0, 1000.0, True, "LuGre sigma1 ~ sqrt(sigma0 M) scale"),
    ("viscous_friction_n_s_per_m", 1.0, 10.0, False, "LuGre sigma2 literature range"),
    ("coulomb_friction_n", 0.1, 2.0, True, "F_c < 2 N (low-friction MQM)"),
    ("static_ratio", 1.1, 1.6, False, "F_s / F_c (static_friction_n = ratio * F_c)"),
    ("stribeck_velocity_m_per_s", 1e-3, 20e-3, True, "v_s 1-20 mm/s"),
    ("inlet_discharge_coeff", 0.005, 0.25, True, "effective area c_d n pi R_h^2 ~ 1e-6 m2; 0.25 = R&H c_d"),
    ("exhaust_discharge_coeff", 0.005, 0.25, True, "as the inlet; separate to allow an exhaust cushion"),
    ("spool_damping_n_s_per_m", 8.0, 250.0, True, "c_s: spool time constant c_s/(2 k_s) ~ 1-30 ms"),
    ("solenoid_gain_n_per_a", _KSOL_LO, _KSOL_HI, False, "K_sol: 0.5 A opens 5-100 % of the port"),
    ("heat_transfer_coeff_w_per_m2_k", 10.0, 100.0, False, "lambda0 literature range"),
    ("piston_seal_leak_area_m2", 1e-9, 3e-8, True, "c_dl A_l ~ 1e-8 m2 (estimate), x/10..x3"),
    ("rod_seal_leak_area_m2", 2e-10, 6e-9, True, "c_dl A_l ~ 2e-9 m2 (estimate), x/10..x3"),
    ("tube_length_m", 0.2, 1.0, False, "L_t ~ 0.5 m (estimate)"),
    ("tube_diameter_m", 2.5e-3, 6e-3, False, "D_t ~ 4 mm (estimate)"),
)
NAMES = tuple(s[0] for s in SPACE)
FIXED = dict(  # not searched: set here so every preset built from the space agrees
    spool_spring_n_per_m=SPOOL_SPRING_N_PER_M,
    spool_mass_kg=SPOOL_MASS_KG,
    spool_travel_m=_PORT_W + _PORT_R,
    port_count=14.0,
    port_radius_m=_PORT_R,
    spool_half_width_m=_PORT_W,
    leak_discharge_coeff=1.0,
    tube_volume_in_chamber=0.0,
    heat_transfer_diameter_m=0.010,
)


def from_unit(u: np.ndarray) -> dict[str, float]:
    """Unit-cube point -> {name: value} in the SI ranges of SPACE."""
    out = {}
    for ui, (name, lo, hi, log, _) in zip(np.clip(u, 0.0, 1.0), SPACE):
        out[name] = math.exp(math.log(lo) + ui * (math.log(hi) - math.log(lo))) if log else lo + ui * (hi - lo)
    return out


def to_unit(values: dict[str, float]) -> np.ndarray:
    """Inverse of from_unit."""
    u = []
    for name, lo, hi, log, _ in SPACE:
        v = values[name]
        u.append((math.log(v / lo) / math.log(hi / lo)) if log else (v - lo) / (hi - lo))
    return np.array(u)


def to_params(values: dict[str, float], base: pg.ActuatorParams | None = None) -> pg.ActuatorParams:
    """An ActuatorParams from searched values (static_ratio -> static_friction_n) and FIXED."""
    base = pg.ActuatorParams() if base is None else base
    v = dict(values)
    ratio = v.pop("static_ratio")
    v["static_friction_n"] = ratio * v["coulomb_friction_n"]
    return base.replace(**FIXED, **v)
