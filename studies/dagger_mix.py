"""How a DAgger student is mixed into its base at run time, chosen on validation episodes.

A student is fitted at residual scale s = 2 (every action reachable, docs/training.md); run at
that scale its imitation error reaches the plant in full. This scores, on the validation episodes
of the training distribution (never a suite's), the trained mix and the gated ones ``scale``
near the reference and the trained scale beyond ``gate`` (the residual config's ``gate`` and
``gate_scale``, pneumatic_gym/rl/residual.py), and with ``--apply`` writes a copy of the run
folder whose config runs the chosen mix.

    python -m studies.dagger_mix runs/dagger_s1 --gates 1,3,10,20,30,50 --scales 0,0.15,0.3,0.5,1
    python -m studies.dagger_mix runs/dagger_s2 --apply 30,0.5 --out runs/dagger_s2_mix
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path

from pneumatic_gym import cli
from pneumatic_gym.benchmark.rollout import kinds_in_turn
from pneumatic_gym.envs import task_of
from pneumatic_gym.rl.hpsearch import VALIDATION, episode_scores, validation_seeds
from pneumatic_gym.rl.loading import load_run
from pneumatic_gym.rl.residual import ResidualAgent
from pneumatic_gym.rl.training import read_config, write_config


@dataclass
class Args:
    """Validation scores of a DAgger run under run-time mixes, or a copy with one applied."""

    run: str = field(default="", metadata=cli.POSITIONAL)
    """the DAgger run folder (pneumatic_gym/rl/dagger.py)"""
    gates: str = ""
    """comma-separated gates in the task's unit, mm (position) or N (force), each with every --scales"""
    scales: str = "0.5"
    """comma-separated residual scales inside the gate"""
    apply: str = ""
    """gate,scale (gate in mm or N): write --out, a copy of the run whose config runs this mix"""
    out: str = ""
    """the copy's folder (must not exist)"""


def mixed(cfg: dict, gate_m: float, scale: float) -> dict:
    """The run config with the residual run at ``scale`` within ``gate_m`` of the reference and
    at the trained scale beyond (the trained scale is kept in args.scale)."""
    res = dict(cfg["hyperparams"]["residual"])
    trained = float(cfg["args"]["scale"])
    res.update(scale=float(scale), gate=float(gate_m), gate_scale=trained)
    return {**cfg, "hyperparams": {**cfg["hyperparams"], "residual": res}}


def _unit(env_id: str) -> tuple[float, str]:
    """(SI per shown unit, its name): mm for the position task, N for the force task."""
    return (1.0, "N") if task_of(env_id) == "force" else (1e-3, "mm")


def scan(args: Args) -> list[dict]:
    cfg = read_config(Path(args.run))
    env_id = cfg["args"]["env_id"]
    kw = {**(cfg["hyperparams"].get("env_kwargs") or {}), "randomize": True}
    episodes = kinds_in_turn(validation_seeds(VALIDATION), kw)
    trained = float(cfg["args"]["scale"])
    si, unit = _unit(env_id)
    mixes = [(None, trained)] + [
        (float(g) * si, float(s)) for g in args.gates.split(",") if g.strip() for s in args.scales.split(",")
    ]
    out = []
    print(
        f"| gate [{unit}] | scale inside | val ITAE [{unit} s²] | val RMSE [{unit}] | faults |\n|---|---|---|---|---|"
    )
    for gate, scale in mixes:
        agent = load_run(args.run).agent
        if not isinstance(agent, ResidualAgent):
            raise ValueError(f"{args.run}: not a residual policy")
        agent = ResidualAgent(agent.base, agent.policy, scale, None if gate is None else (gate, trained))
        s = episode_scores(agent, env_id, episodes, int(cfg["args"].get("n_steps", 2000)))
        out.append({"gate_m": gate, "scale": scale, **s})
        shown = "none" if gate is None else f"{gate / si:g}"
        print(f"| {shown} | {scale:g} | {s['itae'] / si:.3g} | {s['rmse'] / si:.3g} | {s['faults']:.0f} |", flush=True)
    return out


def apply(args: Args) -> Path:
    gate, scale = (float(v) for v in args.apply.split(","))
    if not args.out:
        raise ValueError("out: give the folder of the copy")
    dst = Path(args.out)
    if dst.exists():
        raise FileExistsError(f"{dst} exists; choose another --out")
    src = Path(args.run)
    cfg = read_config(src)
    si, unit = _unit(cfg["args"]["env_id"])
    cfg = mixed(cfg, gate * si, scale)
    tmp = dst.with_name(f".tmp-{dst.name}")
    shutil.copytree(src, tmp, ignore=shutil.ignore_patterns("labels-*.npz"))  # the labels stay with the run
    write_config(tmp, cfg)
    tmp.rename(dst)
    print(f"wrote {dst}: residual scale {scale:g} within {gate:g} {unit}, {cfg['args']['scale']:g} beyond")
    return dst


def main(argv=None):
    args = cli.parse(Args, argv, description=__doc__, prog="python -m studies.dagger_mix")
    if not args.run:
        raise SystemExit("run: give a DAgger run folder")
    if args.apply:
        apply(args)
    else:
        scan(args)


if __name__ == "__main__":
    main()
