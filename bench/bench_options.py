"""Cost of the physical options: ``advance`` on the ``paper`` preset with each option switched on,
as a ratio to the default model measured in the same run (1 ms intervals, h = 100 us, a 2 Hz
current sine through the dead band and saturation; best of repeats, interleaved).

    python -m bench.bench_options [--seconds 2] [--repeats 5]
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np

import pneumatic_gym as pg
from pneumatic_gym import cli
from pneumatic_gym import layout as L
from pneumatic_gym.integrator import advance
from pneumatic_gym.state import empty_history, initial_state

H_S, CTRL_S = 1e-4, 1e-3

VARIANTS = {
    "default (paper)": {},
    "tube_model = 1 (transmission line)": {"tube_model": 1.0},
    "valve_flow_model = 1 (ISO 6358)": {"valve_flow_model": 1.0},
    "coil lag 3 ms + hysteresis 0.02 A + offset 0.05 mm": {
        "coil_time_constant_s": 3e-3,
        "solenoid_hysteresis_a": 0.02,
        "spool_offset_m": 5e-5,
    },
}


@dataclass
class Args:
    """Cost of each physical option of advance, as a ratio to the default model."""

    seconds: float = 2.0
    """simulated seconds per run"""
    repeats: int = 5
    """interleaved repeats; the best of them counts"""

    def __post_init__(self):
        if not self.seconds >= 0.01:
            raise ValueError(f"--seconds = {self.seconds}: must be >= 0.01 s (ten control intervals)")
        if self.repeats < 1:
            raise ValueError(f"--repeats = {self.repeats}: must be >= 1")


def run_once(p: pg.ActuatorParams, seconds: float) -> float:
    """Wall seconds per simulated second."""
    n_sub = int(round(CTRL_S / H_S))
    s, hist, prm, d = initial_state(p, x0_m=-0.05), empty_history(p, H_S), p.pack(), np.zeros(L.ND)
    n = int(seconds / CTRL_S)
    t0 = time.perf_counter()
    for k in range(n):
        a = 0.4 * np.sin(2 * np.pi * 2.0 * k * CTRL_S)
        advance(s, hist, prm, a, -a, 0.0, H_S, n_sub, d)
    return (time.perf_counter() - t0) / seconds


def main(argv=None) -> None:
    a = cli.parse(Args, argv, description=__doc__, prog="python -m bench.bench_options")
    warnings.simplefilter("ignore")
    params = {k: pg.ActuatorParams.paper().replace(**v) for k, v in VARIANTS.items()}
    for p in params.values():
        run_once(p, 0.01)  # compile
    best = {k: np.inf for k in params}
    for _ in range(a.repeats):
        for k, p in params.items():
            best[k] = min(best[k], run_once(p, a.seconds))
    base = best["default (paper)"]
    print("| model | simulated s per wall s | us per 1 ms interval | cost vs default |")
    print("|---|---:|---:|---:|")
    for k, w in best.items():
        print(f"| {k} | {1 / w:.0f} | {w * 1e3:.1f} | {w / base:.2f}x |")


if __name__ == "__main__":
    main()
