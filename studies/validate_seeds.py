"""Which seed ships: every run's score on the validation episodes of its own training
distribution (reset seeds 5000-5047, each reference kind in turn: neither the tuners' nor the
suites' seeds), next to the baselines on the same episodes. The rule of docs/training.md: the
run with the lowest validation ITAE ships, picked before any suite is run.

    python -m studies.validate_seeds runs/rig_pos_s1 runs/rig_pos_s2 runs/rig_pos_s3 --baselines cascade_rig
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from pneumatic_gym import cli
from pneumatic_gym.benchmark.rollout import kinds_in_turn
from pneumatic_gym.envs import task_of
from pneumatic_gym.rl.hpsearch import VALIDATION, episode_scores, validation_seeds
from pneumatic_gym.rl.loading import load_agent
from pneumatic_gym.rl.training import read_config


@dataclass
class Args:
    """Validation ITAE and RMSE of trained runs (and baselines) on their training distribution."""

    runs: tuple[str, ...] = field(default=(), metadata=cli.POSITIONAL)
    """run folders of one task and one training distribution"""
    baselines: str = ""
    """comma-separated baseline names scored on the same episodes (e.g. cascade_rig)"""
    n_steps: int = 2000
    """control steps per episode (the registered episode length)"""


def validate(args: Args) -> dict[str, dict[str, float]]:
    """Score and print every run and baseline; the runs' pick is the last line."""
    if not args.runs:
        raise ValueError("runs: give at least one run folder")
    loaded = [load_agent(r) for r in args.runs]
    hps = [read_config(Path(r))["hyperparams"] for r in args.runs]
    env_ids = {a.env_id for a in loaded}
    plants = {repr(sorted((hp.get("env_kwargs") or {}).items())) for hp in hps}
    if len(env_ids) != 1 or len(plants) != 1:
        raise ValueError("runs: every run must share one task and one training distribution (env_kwargs)")
    env_id = env_ids.pop()
    episodes = kinds_in_turn(validation_seeds(VALIDATION), {**(hps[0].get("env_kwargs") or {}), "randomize": True})
    names = [b.strip() for b in args.baselines.split(",") if b.strip()]
    agents = [(b, load_agent(b, env_id).agent) for b in names] + [(r, a.agent) for r, a in zip(args.runs, loaded)]
    unit, scale = ("N", 1.0) if task_of(env_id) == "force" else ("mm", 1e3)
    out = {}
    print(f"| agent | val ITAE [{unit} s²] | val RMSE [{unit}] | faults |\n|---|---|---|---|")
    for name, agent in agents:
        s = out[name] = episode_scores(agent, env_id, episodes, args.n_steps)
        print(f"| `{name}` | {s['itae'] * scale:.3g} | {s['rmse'] * scale:.3g} | {s['faults']:.0f} |")
    best = min(args.runs, key=lambda r: out[r]["itae"])
    print(f"ships (lowest validation ITAE): {best}")
    return out


def main(argv=None):
    validate(cli.parse(Args, argv, description=__doc__, prog="python -m studies.validate_seeds"))


if __name__ == "__main__":
    main()
