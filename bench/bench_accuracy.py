"""Cost of the accuracy guard on the default path: ``simulate()`` with ``accuracy="warn"`` (the
default: a check run at dt_s / 4 beside the returned one) against ``accuracy="ignore"``.

The paper's runs (a)-(l), paper preset, default step, at the default 0.1 ms samples and at
1 ms samples (an env's control interval); best of ``--reps`` per variant, the two variants
interleaved so a change of machine load hits both. The check run is the same integrator, so
its cost is the steps it takes; what the guard adds on top is Python. Markdown to stdout.

    python -m bench.bench_accuracy [--reps 5]
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import pneumatic_gym as pg
from bench.bench_simulator import machine


def best_times(kw: dict, sample_dt_s: float, reps: int) -> dict[str, float]:
    best = {"ignore": float("inf"), "warn": float("inf")}
    for mode in best:  # compile and warm both paths first
        pg.simulate(**kw, sample_dt_s=sample_dt_s, accuracy=mode)
    for _ in range(reps):
        for mode in best:
            t0 = time.perf_counter()
            pg.simulate(**kw, sample_dt_s=sample_dt_s, accuracy=mode)
            best[mode] = min(best[mode], time.perf_counter() - t0)
    return best


@dataclass
class Args:
    """Cost of simulate()'s accuracy guard on the paper's runs."""

    reps: int = 5
    """repeats of each timing (the best counts)"""


def main(argv: list[str] | None = None) -> int:
    from pneumatic_gym import cli

    args = cli.parse(Args, argv, description=__doc__, prog="python -m bench.bench_accuracy")
    runs = pg.paper_scenarios()
    m = machine()
    print(f"{m['cpu']}, {m['cores']} cores, load {os.getloadavg()[0]:.2f}, numba {m['numba']}\n")
    print("| samples | runs | simulated s | wall s, guard off | wall s, guard on | cost |")
    print("|---|---|---:|---:|---:|---:|")
    for sample in (1e-4, 1e-3):
        off = on = sim = 0.0
        for kw in runs.values():
            b = best_times(kw, sample, args.reps)
            off, on, sim = off + b["ignore"], on + b["warn"], sim + kw["duration_s"]
        print(f"| {1e3 * sample:g} ms | (a)-(l) | {sim:.1f} | {off:.3f} | {on:.3f} | {on / off:.2f}x |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
