"""Auto-tune the PID gains of each task on the nominal plant; writes agents/pid_gains.json.

    python -m agents.tune_pid                      # both tasks, about 15 min on one core
    python -m agents.tune_pid --env-id ServoPneumatic-v0 --max-time-s 120

Objective: the sum of ITAE (integral of t |e| dt per 2 s episode) over a seeded set of the
*training* reference family (the env's own generator, every kind equally often) on the
nominal plant without noise (``randomize=False``). Search in log10 gains: a seeded Sobol
screen of the box, then Nelder-Mead from the best point, stopped by ``--max-evals`` or
``--max-time-s``. One process, one core. The dead band is not tuned: it is computed from
the nominal valve (agents/pid.py).
"""
from __future__ import annotations

import json
import math
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents import cli
from agents.metrics import itae
from agents.pid import DEFAULT_GAINS_PATH, PIDGains, PIDPolicy
from agents.provenance import FINGERPRINT_KEY, simulator_fingerprint
from agents.rollout import Episode, rollout

ENV_IDS = ("ServoPneumatic-v0", "ServoPneumaticForce-v0")
KINDS = ("step", "multistep", "sine", "chirp", "trapezoid", "scurve")
# log10 search box of (kp [1/unit], ki [1/(unit s)], kd [s/unit], T_f [s]); unit = m or N
# T_f >= 1 ms = one control step: a faster filter is no filter at all and the search then
# finds knife-edge gains that fit the tuning references and limit-cycle elsewhere
BOXES = {
    "ServoPneumatic-v0": ((0.0, 3.0), (-1.0, 3.0), (-3.0, 1.0), (-3.0, -1.5)),
    "ServoPneumaticForce-v0": ((-3.0, 0.5), (-3.0, 1.5), (-5.0, -1.0), (-3.0, -1.5)),
}
FAULT_PENALTY = 1e3


@dataclass
class Args:
    """Auto-tune the PID gains on the nominal plant (ITAE over the training reference family)."""

    env_id: str = "all"
    """task to tune: ServoPneumatic-v0, ServoPneumaticForce-v0 or all"""
    n_references: int = 24
    """episodes (2 s each) in the objective, the kinds in turn"""
    seed: int = 0
    """reset seed of the first episode (episode k uses seed + k) and of the Sobol screen"""
    n_screen: int = 32
    """Sobol points screened before Nelder-Mead"""
    max_evals: int = 250
    """objective evaluations per task (screen included)"""
    max_time_s: float = 420.0
    """wall-clock budget per task [s]"""
    out: str = str(DEFAULT_GAINS_PATH)
    """JSON file to update (other tasks' entries are kept)"""

    def __post_init__(self):
        if self.env_id not in ENV_IDS + ("all",):
            raise ValueError(f"--env-id {self.env_id!r}: valid {list(ENV_IDS) + ['all']}")
        for k in ("n_references", "n_screen", "max_evals"):
            if getattr(self, k) < 1:
                raise ValueError(f"--{k.replace('_', '-')} = {getattr(self, k)}: must be >= 1")
        if self.max_time_s <= 0:
            raise ValueError(f"--max-time-s = {self.max_time_s}: must be > 0 s")


def training_episodes(n: int, seed: int) -> list[Episode]:
    return [Episode({"randomize": False}, seed + k, {"reference": {"kind": KINDS[k % len(KINDS)]}})
            for k in range(n)]


def to_gains(theta: np.ndarray) -> PIDGains:
    kp, ki, kd, tf = (10.0 ** np.asarray(theta, dtype=float)).tolist()
    return PIDGains(kp=kp, ki=ki, kd=kd, derivative_filter_s=tf)


def objective(env_id: str, gains: PIDGains, episodes: list[Episode], n_steps: int, policy_proto, envs=None) -> float:
    pol = PIDPolicy(gains, policy_proto.obs_layout, policy_proto.obs_scale, policy_proto.measured_key,
                    policy_proto.pid.dt_s, policy_proto.pid.deadband)
    key = "force_n" if "Force" in env_id else "x_m"
    total = 0.0
    for tr in rollout(pol, env_id, episodes, n_steps, envs=envs):
        total += itae(tr["ref"] - tr[key], pol.pid.dt_s)
        if tr["fault"] or len(tr["ref"]) < n_steps:
            total += FAULT_PENALTY
    return total


class _Budget(Exception):
    pass


def tune(env_id: str, args: Args) -> dict:
    import gymnasium as gym
    from scipy.optimize import minimize
    from scipy.stats import qmc

    env = gym.make(env_id, randomize=False)
    proto = PIDPolicy.from_env(env, PIDGains(1.0, 0.0, 0.0))
    n_steps = env.spec.max_episode_steps
    env.close()
    episodes = training_episodes(args.n_references, args.seed)
    envs = [gym.make(env_id, **e.env_kwargs) for e in episodes]  # reused by every evaluation
    box = np.array(BOXES[env_id])
    t0, evals, best = time.time(), [0], [math.inf, None]

    def f(theta):
        if evals[0] >= args.max_evals or time.time() - t0 > args.max_time_s:
            raise _Budget
        theta = np.clip(theta, box[:, 0], box[:, 1])
        val = objective(env_id, to_gains(theta), episodes, n_steps, proto, envs)
        evals[0] += 1
        if val < best[0]:
            best[0], best[1] = val, theta.copy()
            print(f"  [{evals[0]:4d} {time.time() - t0:6.0f} s] ITAE {val:.6g}  {to_gains(theta)}", flush=True)
        return val

    screen = qmc.scale(qmc.Sobol(4, seed=args.seed).random(args.n_screen), box[:, 0], box[:, 1])
    try:
        for theta in screen:
            f(theta)
        minimize(f, best[1], method="Nelder-Mead", bounds=box,
                 options={"xatol": 1e-3, "fatol": 1e-6, "initial_simplex": _simplex(best[1], box)})
    except _Budget:
        pass
    for e in envs:
        e.close()
    g = to_gains(best[1])
    return {"gains": g.to_dict(), "objective_itae_sum": best[0], "objective": "sum of ITAE [unit s^2] over the episodes",
            "evaluations": evals[0], "wall_time_s": round(time.time() - t0, 1),
            "reference_set": {"env_kwargs": {"randomize": False}, "seeds": [e.seed for e in episodes],
                              "kinds": [e.options["reference"]["kind"] for e in episodes], "episode_steps": n_steps},
            "search": {"log10_box_kp_ki_kd_tf": box.tolist(), "n_screen": args.n_screen, "method": "Sobol + Nelder-Mead"}}


def _simplex(x0, box):
    step = 0.15 * (box[:, 1] - box[:, 0])
    pts = [x0] + [np.clip(x0 + np.eye(4)[j] * step[j], box[:, 0], box[:, 1]) for j in range(4)]
    return np.array(pts)


def main(argv=None):
    args = cli.parse(Args, argv, description=__doc__)
    out = Path(args.out)
    data = json.loads(out.read_text()) if out.exists() else {}
    fingerprint = simulator_fingerprint()  # the simulator the tuning runs on
    for env_id in (ENV_IDS if args.env_id == "all" else (args.env_id,)):
        print(f"tuning {env_id} ...", flush=True)
        entry = tune(env_id, args)
        entry["command"] = ("python -m agents.tune_pid " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:]))).strip()
        entry["date"] = time.strftime("%Y-%m-%dT%H:%M:%S")
        entry[FINGERPRINT_KEY] = fingerprint
        data[env_id] = entry
        tmp = out.with_name(f".{out.name}.tmp")
        tmp.write_text(json.dumps(data, indent=2) + "\n")
        tmp.replace(out)
        print(f"{env_id}: {entry['gains']}  ITAE sum {entry['objective_itae_sum']:.6g}", flush=True)


if __name__ == "__main__":
    main()
