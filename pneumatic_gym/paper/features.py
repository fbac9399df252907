"""Pure extractors of the paper's reported figures from sampled trajectories (SI units).

Every function takes plain arrays (time ``t`` [s], position ``x`` [m], velocity ``v``
[m/s], pressure [Pa]) so it can be checked on synthetic signals with a closed-form answer.
The definitions, chosen because the paper states its figures only in words:

* peak speed: the sample of ``v`` with the largest magnitude, sign kept;
* dead time: first time the rod has left its start by more than ``threshold_m`` (0.1 mm,
  well above LuGre pre-sliding with sigma0 >= 1e5 N/m and a few N);
* abrupt speed drop: the largest fractional loss of speed ``(|v|(t) - min |v| over
  (t, t + window]) / |v|(t)`` over windows that end before the rod touches a stop, so an
  end-of-stroke impact is not counted, only a deceleration while still moving (the paper
  blames air compressed in the exhaust-side chamber);
* stop time: earliest time after which |v| stays below ``v_tol_m_per_s`` until ``t_end_s``;
* reversals: sign changes of v counted only between samples where |v| > ``v_tol_m_per_s``,
  so numerical dither around zero is not an oscillation;
* amplitude: max |x - x(0)|; final offset: x(end) - x(0).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

DEAD_TIME_THRESHOLD_M = 1e-4
DROP_WINDOW_S = 5e-3
STOP_TOLERANCE_M_PER_S = 0.01  # 1 % of the ~1 m/s peak of the 20 N runs
STOP_MARGIN_M = 1e-4  # closer than this to a stop counts as touching it


def peak_speed(v: np.ndarray) -> float:
    """Signed velocity [m/s] of largest magnitude."""
    v = np.asarray(v, dtype=float)
    return float(v[np.argmax(np.abs(v))])


def dead_time(t: np.ndarray, x: np.ndarray, threshold_m: float = DEAD_TIME_THRESHOLD_M) -> float:
    """First time [s] with |x - x(0)| > threshold_m; nan if the rod never moves that far."""
    moved = np.abs(np.asarray(x, dtype=float) - x[0]) > threshold_m
    return float(t[np.argmax(moved)]) if moved.any() else math.nan


def speed_drop(
    t: np.ndarray,
    x: np.ndarray,
    v: np.ndarray,
    half_stroke_m: float,
    window_s: float = DROP_WINDOW_S,
    margin_m: float = STOP_MARGIN_M,
) -> tuple[float, float]:
    """(largest fractional speed loss within window_s [-], the window's start time [s]).

    Only windows during which the rod stays clear of both stops (|x| < half_stroke_m -
    margin_m) count, so the impact at the end of the stroke is not a "drop".
    Returns (0, nan) when the speed never decreases while moving.
    """
    t = np.asarray(t, dtype=float)
    s = np.abs(np.asarray(v, dtype=float))
    free = np.abs(np.asarray(x, dtype=float)) < half_stroke_m - margin_m
    w = max(1, int(round(window_s / (t[1] - t[0]))))
    if len(t) <= w:
        return 0.0, math.nan
    later_min = sliding_window_view(s, w + 1)[:, 1:].min(axis=1)
    ok = sliding_window_view(free, w + 1).all(axis=1) & (s[: len(later_min)] > 0.0)
    frac = np.where(ok, (s[: len(later_min)] - later_min) / np.where(ok, s[: len(later_min)], 1.0), 0.0)
    i = int(np.argmax(frac))
    return (float(frac[i]), float(t[i])) if frac[i] > 0.0 else (0.0, math.nan)


def stop_time(t: np.ndarray, v: np.ndarray, t_end_s: float, v_tol_m_per_s: float = STOP_TOLERANCE_M_PER_S) -> float:
    """Earliest time [s] after which |v| <= v_tol until t_end_s; nan if still moving at t_end_s."""
    t = np.asarray(t, dtype=float)
    sel = t <= t_end_s + 1e-12
    moving = np.abs(np.asarray(v, dtype=float)[sel]) > v_tol_m_per_s
    if not moving.any():
        return float(t[0])
    last = len(moving) - 1 - np.argmax(moving[::-1])
    return math.nan if last == len(moving) - 1 else float(t[sel][last + 1])


def reversals(
    t: np.ndarray, v: np.ndarray, t_end_s: float = math.inf, v_tol_m_per_s: float = STOP_TOLERANCE_M_PER_S
) -> int:
    """Number of velocity sign changes up to t_end_s, ignoring samples with |v| <= v_tol."""
    v = np.asarray(v, dtype=float)[np.asarray(t) <= t_end_s + 1e-12]
    sig = np.sign(v[np.abs(v) > v_tol_m_per_s])
    return int(np.count_nonzero(sig[1:] != sig[:-1]))


def amplitude(x: np.ndarray) -> float:
    """max |x - x(0)| [m]."""
    x = np.asarray(x, dtype=float)
    return float(np.max(np.abs(x - x[0])))


def final_offset(x: np.ndarray) -> float:
    """x(end) - x(0) [m]."""
    return float(x[-1] - x[0])


def peak(p: np.ndarray) -> float:
    """Largest sample of p (e.g. a chamber pressure [Pa])."""
    return float(np.max(p))


def rise_before(t: np.ndarray, p: np.ndarray, t_s: float) -> float:
    """p(t_s) - p(0): how much a pressure rose before time t_s (linear interpolation)."""
    return float(np.interp(t_s, t, p) - p[0]) if math.isfinite(t_s) else math.nan
