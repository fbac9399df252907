"""The tube that holds air (tube_model = 1, physics/tube.py) against independent facts: the wave
transit time L/c, the laminar pressure drop of Hagen-Poiseuille, the RC filling time of a
tube plus volume, mass conservation with the air an acoustic line holds, passivity, and the
paper's resistive pipe as the limit of a tube with negligible volume."""

import math

import numpy as np
import pytest

import pneumatic_gym as pg
from pneumatic_gym import layout as L
from pneumatic_gym.integrator import advance
from pneumatic_gym.jit import JIT_DISABLED
from pneumatic_gym.physics.pipe import pipe_constants
from pneumatic_gym.physics.tube import air_mass_kg, chamber_end, half_resistance_k, line_constants
from pneumatic_gym.state import chamber_masses_kg, empty_history, initial_state

PAPER = pg.ActuatorParams.paper()
# seconds-long runs: as plain Python (NUMBA_DISABLE_JIT=1, tests/physics/test_nojit.py) they take
# a minute; the shorter runs below exercise the same kernels
long_run = pytest.mark.skipif(JIT_DISABLED, reason="seconds of simulated time: too slow without JIT")
GAMMA, R_GAS, T_GAS = PAPER.heat_capacity_ratio, PAPER.gas_constant_j_per_kg_k, PAPER.supply_temperature_k
C_SOUND = math.sqrt(GAMMA * R_GAS * T_GAS)
MU = PAPER.air_viscosity_pa_s


def rig(**changes) -> pg.ActuatorParams:
    """A test rig: no seal leaks, the rod held by a large friction (fixed chamber volumes),
    wide valves (c_d = 1, 200 ports: a negligible orifice drop next to the tube), tube_model 1."""
    base = dict(
        tube_model=1.0,
        piston_seal_leak_area_m2=0.0,
        rod_seal_leak_area_m2=0.0,
        coulomb_friction_n=1e4,
        static_friction_n=1e5,
        inlet_discharge_coeff=1.0,
        exhaust_discharge_coeff=1.0,
        port_count=200.0,
    )
    return PAPER.replace(**{**base, **changes})


def open_current(p: pg.ActuatorParams) -> float:
    """A current [A] that drives a spool onto its travel limit (valve fully open)."""
    return 1.5 * 2.0 * p.spool_spring_n_per_m * p.spool_travel_m / p.solenoid_gain_n_per_a


def hp_resistance(length, diameter, rho):
    """Hagen-Poiseuille: dp = 128 mu L Q / (pi D^4), Q = m / rho  [Pa s/kg]."""
    return 128.0 * MU * length / (math.pi * diameter**4 * rho)


def test_line_constants_are_acoustic():
    z, tau = line_constants(2.0, 4e-3, GAMMA, R_GAS, T_GAS)
    assert tau == pytest.approx(2.0 / C_SOUND, rel=1e-12)
    assert z == pytest.approx(C_SOUND / (math.pi * 4e-6), rel=1e-12)  # p' = rho c u' = (c / A) m'


def test_half_resistance_is_half_hagen_poiseuille_in_laminar_flow():
    d, length, p = 2e-3, 5.0, 3e5
    area, r_lam, rough, f_hi = pipe_constants(d, 1.5e-6, MU)
    m = 1e-5  # Re = m D / (A mu) ~ 350
    r_half = half_resistance_k(m, p, T_GAS, length, d, area, r_lam, rough, f_hi, MU, R_GAS)
    assert r_half == pytest.approx(0.5 * hp_resistance(length, d, p / (R_GAS * T_GAS)), rel=1e-12)


def test_chamber_end_solves_its_wave_equation():
    """m (Z + R/2(m)) = W+ - p_ch, also where the resistance grows with the flow (turbulent)."""
    d, length = 4e-3, 1.0
    area, r_lam, rough, f_hi = pipe_constants(d, 1.5e-6, MU)
    z, _ = line_constants(length, d, GAMMA, R_GAS, T_GAS)
    for w_in, p_ch in ((5e5, 2e5), (2e5, 5e5), (3e5 + 10.0, 3e5)):
        m, dm, w_out = chamber_end(w_in, p_ch, z, T_GAS, length, d, area, r_lam, rough, f_hi, MU, R_GAS)
        p_mid = 0.5 * (w_in + p_ch)
        r = half_resistance_k(m, p_mid, T_GAS, length, d, area, r_lam, rough, f_hi, MU, R_GAS)
        assert m * (z + r) == pytest.approx(w_in - p_ch, rel=1e-9)
        assert w_out == pytest.approx(w_in - 2.0 * z * m, rel=1e-12)  # W- = p - Z m, p = W+ - Z m
        assert -1.0 / z < dm < 0.0


def test_a_pressure_wave_needs_length_over_c_to_cross():
    p = rig(tube_length_m=3.0, tube_diameter_m=4e-3)
    h = 1e-5
    tr = pg.simulate(p, 0.015, (open_current(p), 0.0), dt_s=h, sample_dt_s=h)
    t_valve = tr.t[np.argmax(tr.mdot_valve1 > 0.0)]
    t_chamber = tr.t[np.argmax(tr.mdot_chamber1 > 0.0)]
    assert t_valve > 0.0
    assert t_chamber - t_valve == pytest.approx(3.0 / C_SOUND, abs=2 * h)
    assert np.all(tr.p1[tr.t < t_valve + 3.0 / C_SOUND - 2 * h] == PAPER.ambient_pressure_pa)


@long_run
def test_steady_laminar_drop_is_hagen_poiseuille():
    """Supply -> tube 1 -> chamber 1 -> piston-seal leak -> chamber 2 -> tube 2 -> exhaust, with
    walls that hold the chambers at T_a (so the flow settles within a second)."""
    length, d = 5.0, 2e-3
    p = rig(tube_length_m=length, tube_diameter_m=d, piston_seal_leak_area_m2=2e-8, heat_transfer_coeff_w_per_m2_k=1e4)
    i = open_current(p)
    tr = pg.simulate(p, 1.5, (i, -i), sample_dt_s=1e-3)
    m = tr.mdot_chamber1[-1]
    late = tr.t > 1.3
    assert np.ptp(tr.mdot_chamber1[late]) < 1e-3 * m  # steady
    assert m * d / (math.pi * d * d / 4 * MU) < 2300.0  # laminar
    assert tr.mdot_chamber2[-1] == pytest.approx(-m, rel=1e-3)  # the same flow leaves chamber 2
    p_sup, p_atm = p.supply_pressure_pa, p.ambient_pressure_pa
    rho1 = 0.5 * (p_sup + tr.p1[-1]) / (R_GAS * T_GAS)
    rho2 = 0.5 * (p_atm + tr.p2[-1]) / (R_GAS * T_GAS)
    assert p_sup - tr.p1[-1] == pytest.approx(hp_resistance(length, d, rho1) * m, rel=0.01)
    assert tr.p2[-1] - p_atm == pytest.approx(hp_resistance(length, d, rho2) * m, rel=0.01)


@long_run
def test_filling_time_constant_of_tube_and_volume():
    """A small overpressure dp0 in a large volume V vents through a long thin tube: dp = dp0
    exp(-t / tau), tau = R_HP V / (gamma R T) (adiabatic chamber; laminar, linear resistance;
    the tube's own compliance, 0.8 % of the chamber's, adds about a third of itself)."""
    length, d, vol = 5.0, 2e-3, 2e-3
    p = rig(tube_length_m=length, tube_diameter_m=d, dead_volume_1_m3=vol, heat_transfer_coeff_w_per_m2_k=0.0)
    p_atm = p.ambient_pressure_pa
    x0 = -0.5 * p.stroke_m  # chamber 1 is its dead volume
    tr = pg.simulate(p, 3.0, (-open_current(p), 0.0), x0_m=x0, p1_0_pa=p_atm + 1000.0, sample_dt_s=1e-3)
    dp = tr.p1 - p_atm
    window = (tr.t > 0.5) & (tr.t < 3.0)
    slope = np.polyfit(tr.t[window], np.log(dp[window]), 1)[0]
    tube_c = (math.pi * d * d / 4 * length) / (GAMMA * R_GAS * T_GAS)
    tau = hp_resistance(length, d, p_atm / (R_GAS * T_GAS)) * (vol / (GAMMA * R_GAS * T_GAS) + tube_c / 3.0)
    assert -1.0 / slope == pytest.approx(tau, rel=0.02)


def test_mass_is_conserved_with_the_air_the_tube_holds():
    p = rig(tube_length_m=1.0, tube_diameter_m=4e-3)
    h = 1e-5
    s, hist, prm, dg = initial_state(p), empty_history(p, h), p.pack(), np.zeros(L.ND)
    z, tau = line_constants(p.tube_length_m, p.tube_diameter_m, GAMMA, R_GAS, T_GAS)
    area = math.pi * p.tube_diameter_m**2 / 4

    def held() -> float:
        rows = [(int(s[L.HEAD]) - k) % hist.shape[0] for k in range(hist.shape[0])]
        tubes = sum(air_mass_kg(hist[rows, f], hist[rows, b], h, tau, area, C_SOUND) for f, b in ((2, 3), (4, 5)))
        return float(sum(chamber_masses_kg(p, s))) + tubes

    advance(s, hist, prm, 0.0, 0.0, 0.0, h, 0, dg)
    m0 = held()
    # at rest the lines are uniform: A L p / c^2 each (the acoustic measure; see air_mass_kg)
    lines_at_rest = 2 * area * p.tube_length_m * p.ambient_pressure_pa / C_SOUND**2
    assert m0 == pytest.approx(lines_at_rest + sum(chamber_masses_kg(p, s)), rel=1e-9)
    i = open_current(p)
    drawn = []
    for k in range(40):  # 40 ms: fill (the wave overshoots p_sup at the closed chamber, air flows
        # back into the supply), then close and let the waves ring
        advance(s, hist, prm, i if k < 15 else 0.0, 0.0, 0.0, h, 100, dg)
        drawn.append((held() - m0, s[L.MAIR]))
    total = drawn[-1][1]
    assert total > 1e-4
    # a wave front inside the line is integrated to about A h dW / (2 c) (trapezoid in time)
    assert max(abs(a - b) for a, b in drawn) < 2e-3 * total


def test_passive_no_oscillation_left_around_ambient():
    """The delay-only pipe had to delay the opening, not the flow, to avoid a limit cycle around
    p_atm (docs/model.md); the line vents to ambient and stays there."""
    p = PAPER.replace(tube_model=1.0)
    tr = pg.simulate(p, 1.0, (-1.0, -1.0), p1_0_pa=p.supply_pressure_pa, p2_0_pa=p.supply_pressure_pa, sample_dt_s=1e-4)
    late = tr.t > 0.8
    for pc in (tr.p1, tr.p2):
        assert abs(pc[-1] - p.ambient_pressure_pa) < 50.0
        assert np.ptp(pc[late]) < 20.0


def test_ringing_decays_after_a_pulse():
    """A 3 ms pulse, then both valves closed: the waves reflect between the closed valve and the
    chamber and lose energy only in the end resistances; the swing of p1 never grows."""
    p = rig(tube_length_m=2.0, tube_diameter_m=3e-3)
    i = open_current(p)
    tr = pg.simulate(p, 0.3, lambda t: (i if t < 0.003 else 0.0, 0.0), sample_dt_s=1e-4)
    swings = [np.ptp(tr.p1[(tr.t >= a) & (tr.t < a + 0.025)]) for a in np.arange(0.025, 0.3, 0.025)]
    assert swings[0] > 1e3  # it rings
    assert all(b <= a * (1 + 1e-9) for a, b in zip(swings, swings[1:]))
    assert swings[-1] < 0.5 * swings[0]


def test_short_tube_tends_to_the_resistive_pipe():
    """As the tube shrinks (transit time, volume and friction all vanish) the line fills like
    the paper's pipe: the gap halves at least from 5 cm to 2 cm of ø2 mm tube."""
    run = dict(duration_s=0.05, currents_a=(0.5, -0.5), sample_dt_s=1e-3)
    gaps = []
    for length in (0.05, 0.02):
        short = dict(tube_length_m=length, tube_diameter_m=2e-3)
        line = pg.simulate(PAPER.replace(tube_model=1.0, **short), **run)
        pipe = pg.simulate(PAPER.replace(**short), **run)
        gaps.append((np.max(np.abs(line.p1 - pipe.p1)), np.max(np.abs(line.x - pipe.x))))
    (dp_a, dx_a), (dp_b, dx_b) = gaps
    assert dp_b < 0.5 * dp_a and dx_b < 0.5 * dx_a
    assert dp_b < 5e-3 * PAPER.supply_pressure_pa and dx_b < 1e-3


def test_options_are_validated():
    with pytest.raises(ValueError, match="tube_model"):
        PAPER.replace(tube_model=0.5)
    with pytest.raises(ValueError, match="count the tube's air twice"):
        PAPER.replace(tube_model=1.0, tube_volume_in_chamber=1.0)
