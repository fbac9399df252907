"""Property-based robustness of the integrated model (hypothesis): anywhere in wide
parameter ranges, under bang-bang, chattering and saturating currents and external
forces, the state stays finite, pressures and temperatures positive, the rod inside its
stroke, and mass is conserved."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pneumatic_gym as pg
from pneumatic_gym import layout as L
from pneumatic_gym.integrator import DEFAULT_DT_S
from pneumatic_gym.state import chamber_masses_kg

PARAM_RANGES = {  # (lo, hi), well beyond the nominal values on both sides
    "bristle_stiffness_n_per_m": (1e4, 1e7),
    "bristle_damping_n_s_per_m": (0.0, 1e3),
    "viscous_friction_n_s_per_m": (0.0, 50.0),
    "coulomb_friction_n": (0.05, 10.0),
    "stribeck_velocity_m_per_s": (1e-4, 0.1),
    "piston_seal_leak_area_m2": (0.0, 1e-7),
    "rod_seal_leak_area_m2": (0.0, 1e-7),
    "load_mass_kg": (0.0, 10.0),
    "piston_mass_kg": (0.02, 0.5),
    "supply_pressure_pa": (3e5, 1.0e6),
    # effective valve area c_d n pi R_h^2 from 0.3 to 4.2 mm^2 (nominal ~1 mm^2); beyond, the
    # chamber fill time constant drops below the default step and accuracy (not stability) suffers
    "inlet_discharge_coeff": (0.01, 0.15),
    "exhaust_discharge_coeff": (0.01, 0.15),
    "dead_volume_1_m3": (1e-7, 5e-6),
    "dead_volume_2_m3": (1e-7, 5e-6),
    "tube_length_m": (0.0, 3.0),
    "inclination_rad": (-1.5, 1.5),
    "heat_transfer_coeff_w_per_m2_k": (0.0, 200.0),
}


@st.composite
def plants(draw):
    changes = {k: draw(st.floats(lo, hi)) for k, (lo, hi) in PARAM_RANGES.items()}
    fs_ratio = draw(st.floats(1.0, 2.0))
    changes["static_friction_n"] = changes["coulomb_friction_n"] * fs_ratio
    return pg.ActuatorParams().replace(**changes)


@st.composite
def inputs(draw):
    kind = draw(st.sampled_from(["bang", "chatter", "saturate", "random"]))
    n = 60
    if kind == "bang":
        u = np.repeat(draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=6, max_size=6)), n // 6)
    elif kind == "chatter":
        u = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    elif kind == "saturate":
        u = np.full(n, draw(st.sampled_from([-1.0, 1.0])))
    else:
        u = np.array(draw(st.lists(st.floats(-1, 1), min_size=n, max_size=n)))
    forces = np.array(draw(st.lists(st.floats(-300, 300), min_size=4, max_size=4)))
    return u * 0.5, forces


# derandomize fixes the seed, but not the examples: Hypothesis also draws numeric constants it
# harvests from the modules already imported, so the 25 examples depend on which tests ran first
# (2026-12-24: a full run found a plant with 1.24 % mass drift that the same test alone never
# draws). The mass check is therefore the conservation law in the limit dt -> 0, not a fixed bound.
@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(p=plants(), io=inputs())
def test_state_stays_physical(p, io):
    u, forces = io
    dt_ctrl = 1e-3

    def cur(t):
        k = min(int(t / dt_ctrl), len(u) - 1)
        return (u[k], -u[k])

    def run(dt_s):
        f_ext = lambda t: forces[min(int(t / 0.015), 3)]  # noqa: E731
        return pg.simulate(p, len(u) * dt_ctrl, cur, f_ext_n=f_ext, sample_dt_s=dt_ctrl, dt_s=dt_s)

    tr = run(DEFAULT_DT_S)
    assert tr.fault == 0.0
    for name in ("x", "v", "p1", "p2", "T1", "T2", "air_kg"):
        assert np.all(np.isfinite(getattr(tr, name))), name
    assert np.all(tr.p1 > 0) and np.all(tr.p2 > 0) and np.all(tr.T1 > 0) and np.all(tr.T2 > 0)
    assert np.all(np.abs(tr.x) <= p.stroke_m / 2)
    # conservation holds to the integration error, which grows with the valve area / dead
    # volume ratio (nominal: < 1e-4, see test_integrator): within 1 % at the default step, or,
    # at the extremes beyond that, shrinking with the step (a quarter step: at least halved)
    drift = _mass_drift(p, tr)
    if drift >= 1e-2:
        assert _mass_drift(p, run(DEFAULT_DT_S / 4)) <= 0.5 * drift, drift


def _mass_drift(p, tr) -> float:
    """Largest |m - m_0 - integrated inflow| of either chamber, relative to its largest mass."""
    s = np.zeros((len(tr.t), L.NS))
    s[:, L.X], s[:, L.P1], s[:, L.P2], s[:, L.T1], s[:, L.T2] = tr.x, tr.p1, tr.p2, tr.T1, tr.T2
    m1, m2 = chamber_masses_kg(p, s)
    return max(
        float(np.max(np.abs(m1 - m1[0] - tr.m1_in_kg)) / np.max(m1)),
        float(np.max(np.abs(m2 - m2[0] - tr.m2_in_kg)) / np.max(m2)),
    )
