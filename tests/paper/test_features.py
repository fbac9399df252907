"""Metric extractors on synthetic signals with closed-form answers, and a reproduction smoke test."""

import json
import math

import numpy as np
import pytest

from pneumatic_gym.paper import features as m
from pneumatic_gym.paper.figures import Figure
from studies.tradeoff import pareto

DT = 1e-4
T = np.arange(0, 0.3 + DT / 2, DT)


def test_peak_speed_keeps_sign():
    v = -2.41 * np.sin(math.pi * T / 0.3)  # peak magnitude 2.41 at t = 0.15 s, negative
    assert m.peak_speed(v) == pytest.approx(-2.41, rel=1e-6)


def test_dead_time_of_parabolic_start():
    # x = x0 + c (t - t0)^2 after t0: |x - x0| passes 0.1 mm at t0 + sqrt(1e-4 / c)
    t0, c = 0.02, 4.0
    x = -0.075 + c * np.clip(T - t0, 0, None) ** 2
    exact = t0 + math.sqrt(1e-4 / c)
    assert exact <= m.dead_time(T, x) <= exact + DT + 1e-12
    assert math.isnan(m.dead_time(T, np.zeros_like(T)))


def test_speed_drop_finds_a_halving_while_moving():
    # 2 m/s, then a linear fall to 1 m/s over 40-42 ms: fraction 1/2; every window of
    # 5 ms that starts in [37, 40] ms holds the whole fall
    v = np.interp(T, [0, 0.04, 0.042, 0.3], [2.0, 2.0, 1.0, 1.0])
    x = np.cumsum(v) * DT - 0.1
    frac, t = m.speed_drop(T, x, v, half_stroke_m=10.0)
    assert frac == pytest.approx(0.5, rel=1e-9)
    assert 0.037 - 1e-9 <= t <= 0.040 + 1e-9


def test_speed_drop_ignores_the_impact_at_the_stop():
    # constant 2 m/s from -L/2 until the rod reaches +L/2, then held: no drop "while moving"
    half = 0.05
    x = np.minimum(-half + 2.0 * T, half)
    v = np.where(x < half, 2.0, 0.0)
    assert m.speed_drop(T, x, v, half_stroke_m=half) == (0.0, pytest.approx(math.nan, nan_ok=True))


def test_stop_time_of_exponential_decay():
    # |v| = v0 exp(-t/tau) reaches tol at tau ln(v0/tol)
    v0, tau, tol = 1.0, 0.01, 0.01
    v = v0 * np.exp(-T / tau)
    exact = tau * math.log(v0 / tol)
    assert exact - DT <= m.stop_time(T, v, 0.1, tol) <= exact + DT
    assert math.isnan(m.stop_time(T, np.ones_like(T), 0.1, tol))  # still moving at the end


def test_reversals_of_a_sine():
    # sin(2 pi f t) over [0, 0.3) s with f = 10 Hz: zeros at k/20 s, k = 1..5 inside
    v = np.sin(2 * math.pi * 10.0 * T[T < 0.3 - DT / 2])
    assert m.reversals(T[T < 0.3 - DT / 2], v, v_tol_m_per_s=0.01) == 5
    assert m.reversals(T, np.exp(-T), v_tol_m_per_s=0.01) == 0  # monotonic decay


def test_amplitude_final_offset_peak_rise():
    x = 0.01 + 0.02 * np.sin(2 * math.pi * T / 0.3) * np.exp(-T / 0.05)
    assert m.amplitude(x) == pytest.approx(np.max(np.abs(x - 0.01)))
    assert m.final_offset(np.linspace(0.0, -0.003, 11)) == pytest.approx(-0.003)
    p = 101325.0 + 1e7 * T  # 10 MPa/s ramp
    assert m.rise_before(T, p, 0.02) == pytest.approx(2e5)
    assert m.peak(p) == pytest.approx(101325.0 + 3e6)


def test_figure_distance_bands():
    two = Figure("k", "", "s", 0.02, 0.015, 0.025, 1.0, 1.0)
    assert two.distance(0.02) == 0.0 and two.distance(0.025) == pytest.approx(1.0)
    assert two.distance(0.01) == pytest.approx(2.0) and two.distance(math.nan) == 10.0
    at_least = Figure("k", "", "-", 0.2, 0.2, math.inf, 1.0, 0.1)
    assert at_least.distance(0.5) == 0.0 and at_least.distance(0.1) == pytest.approx(1.0)
    none = Figure("k", "", "-", 0.0, 0.0, 0.0, 1.0, 1.0)
    assert none.distance(0) == 0.0 and none.distance(3) == 3.0


def test_pareto_front():
    a = np.array([1.0, 2.0, 3.0, 1.5, 2.5])
    b = np.array([3.0, 1.0, 0.5, 3.5, 1.5])  # (1.5, 3.5) and (2.5, 1.5) are dominated
    assert pareto(a, b) == [(1.0, 3.0), (2.0, 1.0), (3.0, 0.5)]


def test_reproduce_paper_writes_its_files(tmp_path):
    from pneumatic_gym.paper import reproduce as reproduce_paper

    assert reproduce_paper.main(["--out", str(tmp_path)]) == 0
    for name in ("fig_ad.png", "fig_eh.png", "fig_il.png", "table.md", "table.json"):
        assert (tmp_path / name).stat().st_size > 0
    table = json.loads((tmp_path / "table.json").read_text())
    assert {r["key"] for r in table["figures"]} >= {"speed_a", "dead_a", "p2_peak_h", "amp_ratio"}
