"""Held-out scores of cascade gains, for design decisions made before the suite.

    python -m studies.heldout shipped=pneumatic_gym/control/gains/cascade.json other=runs/tune/cascade.json
    python -m studies.heldout --env-id ServoPneumatic-v0 shipped=pneumatic_gym/control/gains/cascade.json

Three sets, neither the tuner's (reset seeds 0-23) nor the suite's (pneumatic_gym/benchmark/suite.py):
*validation* = the training distribution (randomized plants, every reference kind in turn)
on reset seeds 7000-7119; *hard corner* and *light corner* = the two corners of the training
box (``corner_params``: 1 kg load, +0.2 rad, long tube, ... and their opposites; the force task
adds the contact's corner) on development seeds 6000-6011. Prints mean RMSE, ITAE and ss error
(mm or N), air [g] and faults per set, then the per-kind ITAE as JSON. A gains argument is a
gains file (its entry for the env id) or a plain gains dict.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field

import numpy as np

from pneumatic_gym import cli

ENV_ID = "ServoPneumaticForce-v0"
"""The default task (the script began as the force approach's evidence)."""


@dataclass
class Args:
    """Held-out scores (validation set and the two training-box corners) of cascade gains."""

    gains: tuple[str, ...] = field(default=(), metadata=cli.POSITIONAL)
    """NAME=PATH of a gains file or gains dict (JSON), one or more"""
    n_val: int = 120
    """validation episodes (reset seeds 7000, 7001, ...)"""
    n_corner: int = 12
    """episodes per corner (development seeds 6000, 6001, ...)"""
    env_id: str = ENV_ID
    """task: ServoPneumatic-v0 or ServoPneumaticForce-v0"""

    def __post_init__(self):
        from pneumatic_gym.envs import ENV_IDS

        bad = [g for g in self.gains if "=" not in g]
        if bad:
            raise ValueError(f"GAINS {bad}: each must be NAME=PATH")
        if self.n_val < 1 or self.n_corner < 1:
            raise ValueError(f"--n-val and --n-corner must be >= 1, got {self.n_val}, {self.n_corner}")
        if self.env_id not in ENV_IDS:
            raise ValueError(f"--env-id {self.env_id!r}: valid {list(ENV_IDS)}")


def episode_sets(n_val: int = 120, n_corner: int = 12, env_id: str = ENV_ID) -> dict:
    from pneumatic_gym.benchmark.rollout import kinds_in_turn
    from pneumatic_gym.benchmark.suite import corner_params
    from pneumatic_gym.envs import task_of
    from pneumatic_gym.envs.task import make_spec

    force = task_of(env_id) == "force"
    spec = make_spec(task="force" if force else "position", randomize=True)
    hard = corner_params(spec.nominal, spec.ranges, True, force)
    light = corner_params(spec.nominal, spec.ranges, False, force)

    kw = {"randomize": True}
    corner = range(6000, 6000 + n_corner)
    return {
        "validation": kinds_in_turn(range(7000, 7000 + n_val), kw),
        "hard_corner": kinds_in_turn(corner, kw, params=hard),
        "light_corner": kinds_in_turn(corner, kw, params=light),
    }


def score(gains: dict, sets: dict, env_id: str = ENV_ID) -> dict:
    import gymnasium as gym

    from pneumatic_gym.benchmark import metrics as M
    from pneumatic_gym.benchmark.rollout import rollout
    from pneumatic_gym.control.baselines import get
    from pneumatic_gym.envs import task_of

    b = get("cascade")
    env = gym.make(env_id, randomize=True)
    dt = float(env.unwrapped.control_dt_s)  # type: ignore[attr-defined]
    key, unit = ("force_n", 1.0) if task_of(env_id) == "force" else ("x_m", 1e3)  # N, or m -> mm
    out = {}
    for name, eps in sets.items():
        trs = rollout(b.policy(env, b.gains_type()(**gains)), env_id, eps, 2000)
        rows = [M.episode_metrics(t[key], t["ref"], t["actions"], float(t["air_kg"].sum()), dt) for t in trs]
        m: dict = {k: unit * float(np.nanmean([r[k] for r in rows])) for k in ("rmse", "itae", "steady_state_error")}
        m["air_g"] = 1e3 * float(np.mean([r["air_consumption_kg"] for r in rows]))
        m["faults"] = int(sum(bool(t["fault"]) for t in trs))
        kinds = [e.options["reference"]["kind"] for e in eps]
        m["itae_per_kind"] = {
            k: unit * float(np.mean([r["itae"] for r, q in zip(rows, kinds) if q == k])) for k in sorted(set(kinds))
        }
        out[name] = m
    env.close()
    return out


def main(argv=None):
    args = cli.parse(Args, argv, description=__doc__, prog="python -m studies.heldout")
    warnings.filterwarnings("ignore")
    sets = episode_sets(args.n_val, args.n_corner, args.env_id)
    res = {}
    for item in args.gains:
        name, path = item.split("=", 1)
        with open(path) as f:
            d = json.load(f)
        res[name] = score(d[args.env_id]["gains"] if args.env_id in d else d, sets, args.env_id)
        for s, m in res[name].items():
            print(name, s, " ".join(f"{k} {v:.4g}" for k, v in m.items() if k != "itae_per_kind"), flush=True)
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
