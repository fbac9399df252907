"""Steady-state error of the benchmark suite split by how long each set point is held.

    python -m studies.ss_by_segment [--env-id ServoPneumatic-v0] [--agents pid,cascade,DIR ...]

The suite's ``steady_state_error`` is |x - r| averaged over the last 20 % of every constant
stretch after a step. A multistep holds a level for 0.2-0.8 s, so on a 150 mm move the last
20 % of a 0.25 s hold can still be transient. This script rolls the agents on suite v1 and
prints the per-segment error binned by the hold length [s], so the headline figure can be
read as "error after settling" (long holds) versus "not yet settled" (short holds).
It also prints the suite's figure (mean over the scenarios with steps) beside the same figure
with the last ``--before-jump-ms`` of every hold that ends in another jump left out: a
controller that previews the reference leaves the old level that early, and the suite's
window counts it. The suite itself is unchanged (SUITE_VERSION 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pneumatic_gym import cli

BINS_S = ((0.0, 0.2), (0.2, 0.4), (0.4, 0.8), (0.8, math.inf))
SS_FRACTION = 0.2  # the share of a segment that pneumatic_gym.benchmark.metrics.step_metrics scores


@dataclass
class Args:
    """Steady-state error of the suite's step segments, binned by hold length."""

    env_id: str = "ServoPneumatic-v0"
    """task: ServoPneumatic-v0 or ServoPneumaticForce-v0"""
    agents: str = "pid,cascade"
    """comma-separated baselines or policy folders"""
    before_jump_ms: int = 30
    """left out before a next jump [ms] (the cascade's lead)"""

    def __post_init__(self):
        from pneumatic_gym.envs import ENV_IDS

        if self.env_id not in ENV_IDS:
            raise ValueError(f"--env-id {self.env_id!r}: valid {list(ENV_IDS)}")
        if not all(a.strip() for a in self.agents.split(",")):
            raise ValueError(f"--agents {self.agents!r}: a comma-separated list of agents, none empty")
        if self.before_jump_ms < 0:
            raise ValueError(f"--before-jump-ms = {self.before_jump_ms}: must be >= 0")


def segment_errors(trace: dict, key: str, dt_s: float, cut_steps: int = 0) -> list[tuple[float, float]]:
    """``(hold [s], mean |y - r| over the segment's last SS_FRACTION [unit])`` per step segment;
    ``cut_steps`` > 0 leaves out the last steps of a window that ends in another jump."""
    from pneumatic_gym.benchmark.metrics import step_segments

    y, r = np.asarray(trace[key], dtype=float), np.asarray(trace["ref"], dtype=float)
    out = []
    for start, stop, _, r1 in step_segments(r):
        k = max(1, math.ceil(SS_FRACTION * (stop - start)))
        end = stop - cut_steps if stop < len(r) else stop
        if end > stop - k:
            out.append(((stop - start) * dt_s, float(np.mean(np.abs(y[stop - k : end] - r1)))))
    return out


def suite_figure(traces: list[dict], key: str, dt_s: float, cut_steps: int = 0) -> float:
    """The suite's steady-state figure: mean over scenarios with steps of their mean segment error."""
    per = [segment_errors(tr, key, dt_s, cut_steps) for tr in traces]
    return float(np.mean([np.mean([e for _, e in segs]) for segs in per if segs]))


def table(rows: dict[str, list[tuple[float, float]]], unit: str, scale: float) -> str:
    """Markdown: mean segment error per hold-length bin, one row per agent."""
    head = [f"{lo:g}-{hi:g} s" if math.isfinite(hi) else f">= {lo:g} s" for lo, hi in BINS_S]
    lines = ["| agent | " + " | ".join(head) + f" | all [{unit}] |", "|---" * (len(head) + 2) + "|"]
    for name, segs in rows.items():
        hold = np.array([s[0] for s in segs])
        err = np.array([s[1] for s in segs]) * scale
        cells = []
        for lo, hi in BINS_S:
            sel = (hold >= lo) & (hold < hi)
            cells.append(f"{err[sel].mean():.2f} (n={sel.sum()})" if sel.any() else "–")
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {err.mean():.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    args = cli.parse(Args, argv, description=__doc__, prog="python -m studies.ss_by_segment")

    import pneumatic_gym  # noqa: F401  (registers the envs)
    from pneumatic_gym.benchmark.rollout import rollout
    from pneumatic_gym.benchmark.suite import build_suite
    from pneumatic_gym.envs import MAX_EPISODE_STEPS, control_dt_s, task_of
    from pneumatic_gym.rl.loading import load_agent

    force = task_of(args.env_id) == "force"
    key, unit, scale = ("force_n", "N", 1.0) if force else ("x_m", "mm", 1e3)
    scenarios = build_suite(args.env_id)
    dt_s, n_steps = control_dt_s(args.env_id), MAX_EPISODE_STEPS
    rows, figures = {}, []
    cut = int(round(args.before_jump_ms * 1e-3 / dt_s))
    for spec in args.agents.split(","):
        loaded = load_agent(spec, args.env_id)
        traces = rollout(loaded.agent, args.env_id, [s.episode for s in scenarios], n_steps)
        rows[loaded.name] = [seg for tr in traces for seg in segment_errors(tr, key, dt_s)]
        whole, early = (scale * suite_figure(traces, key, dt_s, c) for c in (0, cut))
        figures.append(f"| {loaded.name} | {whole:.3f} | {early:.3f} |")
    print(table(rows, unit, scale))
    print(f"\n| agent | suite ss error [{unit}] | without the last {args.before_jump_ms} ms before a next jump |")
    print("|---|---|---|")
    print("\n".join(figures))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
