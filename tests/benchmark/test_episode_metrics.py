"""Metric functions against closed-form cases (numbers from math, not from the code)."""

import math

import numpy as np
import pytest

from pneumatic_gym.benchmark import metrics as M

DT = 1e-3


def test_sine_rmse_and_mae():
    a, f = 0.02, 5.0
    t = np.arange(0, 1.0, DT)  # five whole periods
    e = a * np.sin(2 * np.pi * f * t)
    assert M.rmse(e) == pytest.approx(a / math.sqrt(2), rel=1e-6)
    assert M.mae(e) == pytest.approx(2 * a / math.pi, rel=1e-4)


def test_constant_error_integrals():
    c, n = 0.01, 2001  # T = 2 s
    e = np.full(n, c)
    assert M.iae(e, DT) == pytest.approx(c * 2.0, rel=1e-12)
    assert M.itae(e, DT) == pytest.approx(c * 2.0**2 / 2, rel=1e-6)
    assert M.iae(-e, DT) == pytest.approx(c * 2.0, rel=1e-12)  # sign does not matter


def test_second_order_overshoot():
    zeta, wn = 0.5, 40.0
    t = np.arange(0, 1.0, DT)
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) / math.sqrt(1 - zeta**2) * np.sin(wd * t + math.acos(zeta))
    r = np.ones_like(t)
    m = M.step_metrics(y, r, DT, r_initial=0.0)
    expected = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))  # 16.30 %
    assert m["overshoot_pct"] == pytest.approx(expected, abs=0.05)


def test_first_order_rise_settle_and_offset():
    tau, offset = 0.05, 0.002
    t = np.arange(0, 1.0, DT)
    y0, h = 0.01, 0.03  # step from 10 mm to 40 mm, settling 2 mm short
    r = np.where(t < 0.2, y0, y0 + h)
    ts = np.clip(t - 0.2, 0, None)
    y = np.where(t < 0.2, y0, y0 + (h - offset) * (1 - np.exp(-ts / tau)))
    m = M.step_metrics(y, r, DT, settle_band=0.1)
    assert m["overshoot_pct"] == 0.0
    # 10 %/90 % of the step h are reached at tau ln((h-off)/(h-off-0.1h)) etc.
    hp = h - offset
    t10 = -tau * math.log(1 - 0.1 * h / hp)
    t90 = -tau * math.log(1 - 0.9 * h / hp)
    assert m["rise_time_s"] == pytest.approx(t90 - t10, abs=2 * DT)
    t_settle = -tau * math.log((0.1 * h - offset) / hp)  # enters |y - r| <= 0.1 h
    assert m["settling_time_s"] == pytest.approx(t_settle, abs=2 * DT)
    assert m["steady_state_error"] == pytest.approx(offset, rel=1e-3)


def test_no_steps_gives_nan():
    t = np.arange(0, 1.0, DT)
    r = 0.02 * np.sin(2 * np.pi * 2 * t)
    m = M.step_metrics(r, r, DT)
    assert all(math.isnan(v) for v in m.values())


def test_multi_step_segments():
    r = np.r_[np.zeros(100), np.ones(200), -np.ones(300)]
    segs = M.step_segments(r)
    assert [(s, e, a, b) for s, e, a, b in segs] == [(100, 300, 0.0, 1.0), (300, 600, 1.0, -1.0)]


def test_air_normal_litres():
    rho = 100e3 / (287.05 * 293.15)  # ISO 8778: 1.18837 kg/m^3
    assert M.air_normal_litres(1e-3) == pytest.approx(1e-3 / rho * 1e3, rel=1e-12)
    assert M.air_normal_litres(1e-3) == pytest.approx(0.84149, rel=1e-4)


def test_effort_and_smoothness():
    u = np.array([[1.0, -1.0], [-1.0, 1.0]] * 50)
    assert M.action_smoothness(u) == pytest.approx(2.0)
    assert M.control_effort(u) == pytest.approx(1.0)
    assert M.action_smoothness(np.full((10, 2), 0.3)) == 0.0


def test_normalized():
    n = M.normalized({"rmse": 1.0, "itae": 2.0, "overshoot_pct": math.nan}, {"rmse": 2.0, "itae": 0.0})
    assert n["rmse"] == 0.5 and math.isnan(n["itae"]) and math.isnan(n["overshoot_pct"])
