"""Soak benchmark: many env steps across the randomization space under adversarial actions.

Counts failures: integrator faults (terminated episodes), non-finite observations,
non-positive pressures, and the rod outside its stroke. The goal is zero. Not a test.

    python -m bench.soak --steps 10000000 --num-envs 256 [--widen 1.5] [--out results/soak]

``--widen k`` stretches every scale range ``*U(a,b)`` of the randomization to
``*U(a/k, b*k)`` to probe beyond the training distribution.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import pneumatic_gym  # noqa: F401  (registers the ids)
from pneumatic_gym import cli
from pneumatic_gym.envs import ENV_IDS, env_id_of
from pneumatic_gym.envs.randomization import SCALE, RandomizationRanges
from pneumatic_gym.envs.task import TaskSpec

SCALED = SCALE
"""The scale ranges ``*U(a,b)`` that ``--widen`` stretches: all of them, from the randomization."""


TASKS = sorted(set(ENV_IDS.values()))


@dataclasses.dataclass
class Args:
    """Soak: many env steps across the randomization space under adversarial actions; counts failures."""

    steps: int = 10_000_000
    """total env steps (all sub-envs)"""
    num_envs: int = 256
    """sub-envs of the batched env"""
    task: str = "position"
    """task: position or force"""
    widen: float = 1.0
    """stretch every scale range *U(a,b) to *U(a/k, b*k) by this factor k >= 1"""
    seed: int = 0
    """reset seed and seed of the action programs"""
    out: str = "results/soak"
    """folder of soak_<task>_w<widen>.json"""

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"--task {self.task!r}: valid {TASKS}")
        if self.steps < 1 or self.num_envs < 1 or not self.widen >= 1.0:
            raise ValueError(
                f"--steps and --num-envs must be >= 1 and --widen >= 1, got {self.steps}, {self.num_envs}, {self.widen}"
            )


def widened(k: float) -> RandomizationRanges:
    base = RandomizationRanges()
    return dataclasses.replace(base, **{f: (getattr(base, f)[0] / k, getattr(base, f)[1] * k) for f in SCALED})


def adversarial_actions(rng: np.random.Generator, n: int, step: int, modes: np.ndarray) -> np.ndarray:
    """Per-env action programs: 0 bang-bang (random switching), 1 chattering at the control
    rate, 2 long saturation into a stop, 3 uniform random, 4 antagonistic sweep."""
    a = rng.uniform(-1, 1, (n, 2))
    bang = np.sign(rng.uniform(-1, 1, (n, 1))) * np.array([1.0, -1.0])
    chatter = (1.0 if step % 2 else -1.0) * np.array([[1.0, -1.0]])
    sat = np.where(np.arange(n)[:, None] % 2 == 0, 1.0, -1.0) * np.array([1.0, -1.0])
    sweep = np.sin(2 * np.pi * step / 500.0 + np.arange(n)[:, None]) * np.array([1.0, -1.0])
    out = np.select(
        [modes[:, None] == 0, modes[:, None] == 1, modes[:, None] == 2, modes[:, None] == 3],
        [np.repeat(bang, 1, axis=0), np.broadcast_to(chatter, (n, 2)), sat, a],
        sweep,
    )
    return out.astype(np.float32)


def main(argv=None) -> None:
    args = cli.parse(Args, argv, description=__doc__, prog="python -m bench.soak")
    env_id = env_id_of(args.task)
    env = gym.make_vec(
        env_id, num_envs=args.num_envs, vectorization_mode="vector_entry_point", ranges=widened(args.widen)
    )
    obs, _ = env.reset(seed=args.seed)
    rng = np.random.default_rng(args.seed)
    n = args.num_envs
    half = 0.5 * TaskSpec(task=args.task).nominal.stroke_m  # the stroke is not randomized
    modes = rng.integers(0, 5, n)
    counts = dict(steps=0, episodes=0, faults=0, nonfinite_obs=0, nonpositive_pressure=0, outside_stroke=0)
    p_min = np.inf
    worst: list[dict] = []
    t0 = time.perf_counter()
    k = 0
    while counts["steps"] < args.steps:
        obs, rew, term, trunc, info = env.step(adversarial_actions(rng, n, k, modes))
        k += 1
        counts["steps"] += n
        ended = term | trunc
        counts["episodes"] += int(ended.sum())
        counts["faults"] += int(term.sum())
        counts["nonfinite_obs"] += int((~np.isfinite(obs)).any(axis=1).sum())
        p = np.minimum(info["p1_pa"], info["p2_pa"])
        p_min = min(p_min, float(p.min()))
        counts["nonpositive_pressure"] += int((p <= 0).sum())
        counts["outside_stroke"] += int((np.abs(info["x_m"]) > half + 1e-12).sum())
        if term.any() and len(worst) < 10:
            worst += [{"step": k, "env": int(i), "fault": float(info["fault"][i])} for i in np.flatnonzero(term)]
        if ended.any():
            modes[ended] = rng.integers(0, 5, int(ended.sum()))
    wall = time.perf_counter() - t0
    failures = counts["faults"] + counts["nonfinite_obs"] + counts["nonpositive_pressure"] + counts["outside_stroke"]
    report = dict(
        args=dataclasses.asdict(args),
        **counts,
        failures=failures,
        min_pressure_pa=p_min,
        wall_s=wall,
        env_steps_per_s=counts["steps"] / wall,
        first_faults=worst,
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"soak_{args.task}_w{args.widen:g}.json").write_text(json.dumps(report, indent=1))
    print("| task | widen | env steps | episodes | failures | faults | min p [Pa] | env-steps/s |")
    print("|---|---|---|---|---|---|---|---|")
    print(
        f"| {args.task} | {args.widen:g} | {counts['steps']:,} | {counts['episodes']:,} | {failures} | "
        f"{counts['faults']} | {p_min:.0f} | {counts['steps'] / wall:,.0f} |"
    )


if __name__ == "__main__":
    main()
