"""Experiment design: an informative, safe excitation to record an identification log.

An open-loop current drives the rod into a stop within a fraction of a second (the
differential pressure integrates into motion), so the design is a *recipe*: a position
reference ``x_ref_m`` (steps to random levels, a chirp, slow ramps) tracked by a simple
proportional-derivative loop, plus a pseudo-random binary dither ``dither_a`` added to its
current. The sequence repeats in cycles of ``CYCLE_S`` seconds with new random levels, so
every cycle (and the first few seconds that the global fit stage uses) contains every kind
of excitation. It starts with ``EXHAUST_S`` of both valves to exhaust, which empties both
chambers to ambient pressure: a log without pressure sensors then starts from a known state.

Steps and ramps excite friction at low and high speed (Coulomb, Stribeck, viscous), the
chirp the mass-spring dynamics of the air columns (dead volumes, moving mass, valve
coefficients), the dither the valve dynamics; holds expose the leaks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..atomic import atomic_path
from ..params import ActuatorParams
from .logs import MAX_CURRENT_A
from .sim import closed_loop

EXHAUST_S = 0.3
CYCLE_S = 5.0
KP_A_PER_M = 12.0  # 10 mm error -> 0.12 A: well past the 0.04 A overlap dead band of the valves
KD_A_S_PER_M = 0.15
DITHER_A = 0.06
DITHER_HOLD_S = 0.02  # shortest PRBS hold: above the ~5 ms spool time constant
LEVEL_FRACTION = 0.6  # reference levels within +-60 % of the half stroke
STOP_BAND_M = 0.005
LOOP_LIMIT = 0.9  # the loop's current stays within 90 % of the valve limit


def dead_band_a(params: ActuatorParams) -> float:
    """Steady current [A] below which one of the valves stays shut in some direction.

    The spool settles at x_s = x_off + K_sol i / (2 k_s) and meters only beyond the overlap
    |x_s| > p_w - R_h; the worse direction needs 2 k_s (p_w - R_h + |x_off|) / K_sol, and the play
    hysteresis of width w holds the effective current w / 2 behind the command on a reversal."""
    overlap = params.spool_half_width_m - params.port_radius_m + abs(params.spool_offset_m)
    return (
        2.0 * params.spool_spring_n_per_m * overlap / params.solenoid_gain_n_per_a + 0.5 * params.solenoid_hysteresis_a
    )


def min_current_a(params: ActuatorParams) -> float:
    """Smallest ``max_current_a`` [A] whose loop limit opens both valves both ways: a design
    below it never moves the plant (it stays at the exhaust state)."""
    return dead_band_a(params) / LOOP_LIMIT


@dataclass
class Design:
    """An excitation: per sample ``t_s``, the reference, the dither and the nominal-plant currents."""

    t_s: np.ndarray
    x_ref_m: np.ndarray
    dither_a: np.ndarray
    i1_a: np.ndarray  # currents of the loop on the nominal plant (for open-loop playback)
    i2_a: np.ndarray
    x_nominal_m: np.ndarray  # the nominal plant's position under it
    at_stop_fraction: float  # share of samples within STOP_BAND_M of a stop (nominal plant)

    def write_csv(self, path) -> None:
        """Write the columns ``t_s, i1_a, i2_a, x_ref_m, dither_a`` as CSV, atomically."""
        cols = {
            "t_s": self.t_s,
            "i1_a": self.i1_a,
            "i2_a": self.i2_a,
            "x_ref_m": self.x_ref_m,
            "dither_a": self.dither_a,
        }
        with atomic_path(path) as tmp:
            np.savetxt(
                tmp, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols), comments="", fmt="%.9g"
            )


def reference(duration_s: float, sample_dt_s: float, half_stroke_m: float, seed: int = 0):
    """(t, x_ref, dither): the excitation's reference [m] and dither current [A], per sample."""
    rng = np.random.default_rng(seed)
    n = int(round(duration_s / sample_dt_s)) + 1
    t = np.arange(n) * sample_dt_s
    x_ref = np.zeros(n)
    amp = LEVEL_FRACTION * half_stroke_m
    n0 = int(round(EXHAUST_S / sample_dt_s))
    k = n0
    while k < n:
        tc = t[k : min(n, k + int(round(CYCLE_S / sample_dt_s)))] - t[k]
        seg = np.empty_like(tc)
        # 0-2 s: four steps; 2-3.5 s: chirp 0.3 -> 4 Hz; 3.5-5 s: a slow ramp there and back
        levels = rng.uniform(-amp, amp, 4)
        for j in range(4):
            seg[(tc >= 0.5 * j) & (tc < 0.5 * (j + 1))] = levels[j]
        m = (tc >= 2.0) & (tc < 3.5)
        tau = tc[m] - 2.0
        f0, f1, T = 0.3, 4.0, 1.5
        seg[m] = levels[-1] * np.cos(2 * np.pi * (f0 * tau + 0.5 * (f1 - f0) / T * tau**2))
        m = tc >= 3.5
        tau = tc[m] - 3.5
        start = levels[-1] * np.cos(2 * np.pi * (f0 * T + 0.5 * (f1 - f0) * T))  # the chirp's end
        seg[m] = start + (rng.choice([-1, 1]) * amp - start) * np.sin(np.pi * tau / 1.5) ** 2
        x_ref[k : k + len(seg)] = seg
        k += len(seg)
    hold = max(1, int(round(DITHER_HOLD_S / sample_dt_s)))
    dither = np.repeat(rng.choice([-DITHER_A, DITHER_A], n // hold + 1), hold)[:n]
    dither[:n0] = 0.0
    return t, x_ref, dither


def pd_controller(x_ref, dither, sample_dt_s, max_current_a=MAX_CURRENT_A, exhaust_s=EXHAUST_S):
    """controller(k, x, v) for :func:`sim.closed_loop`: exhaust both chambers for exhaust_s,
    then i1 = -i2 = clip(KP e - KD v + dither) within LOOP_LIMIT (90 %) of max_current_a."""
    n0 = int(round(exhaust_s / sample_dt_s))
    lim = LOOP_LIMIT * max_current_a

    def ctrl(k, x, v):
        if k < n0:
            return -lim, -lim
        u = float(np.clip(KP_A_PER_M * (x_ref[k] - x) - KD_A_S_PER_M * v + dither[k], -lim, lim))
        return u, -u

    return ctrl


def design(
    duration_s: float = 20.0,
    *,
    seed: int = 0,
    sample_dt_s: float = 1e-3,
    params: ActuatorParams | None = None,
    max_current_a: float = MAX_CURRENT_A,
) -> Design:
    """The excitation for ``duration_s`` [s], checked on the nominal plant ``params``."""
    params = ActuatorParams.paper() if params is None else params
    half = 0.5 * params.stroke_m
    t, x_ref, dither = reference(duration_s, sample_dt_s, half, seed)
    run = closed_loop(params, len(t), sample_dt_s, pd_controller(x_ref, dither, sample_dt_s, max_current_a))
    at_stop = float(np.mean(np.abs(run["x"]) > half - STOP_BAND_M))
    cur = run["currents"]
    return Design(t, x_ref, dither, cur[:, 0], cur[:, 1], run["x"], at_stop)
