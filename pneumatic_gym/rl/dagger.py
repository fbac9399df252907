"""Distilling the privileged oracle into an observation-only residual policy (DAgger).

The oracle (:mod:`pneumatic_gym.control.oracle`) plans with the episode's true plant and
state; a deployable controller sees only the observation. DAgger (Ross, Gordon & Bagnell
2011, "A reduction of imitation learning and structured prediction to no-regret online
learning") closes that gap by supervision instead of reward: roll out, label every visited
state with the oracle's action, fit the student to all labels so far, and roll out again
with the student driving more of the time, so it learns to recover from its own mistakes.

- **Student**: a residual on the tuned cascade, run on the observation exactly as the shipped
  residual PPO is (:class:`~pneumatic_gym.rl.residual.ResidualAgent`), with scale 2 by
  default: ``clip(a_base + 2 u, -1, 1)`` reaches every action from every base action, so the
  oracle's full-drive acquisitions are expressible (the RL residual's 0.15 is not; with RL a
  larger scale failed for want of exploration, docs/experiment-log.md; supervision has no
  such problem). The network is an SB3 ``MlpPolicy`` saved as a PPO model with its
  VecNormalize statistics, so ``evaluate.py`` and the deploy runtime load it like any
  shipped policy.
- **Loss**: the squared error of the *applied* action, ``clip(a_base + s clip(u)) - a_oracle``
  (what the plant sees; the clips are SB3's and the residual's), plus a small penalty that
  keeps u inside [-1, 1] where SB3 would clip it.
- **Mixing**: iteration i drives with the oracle with probability beta_i = beta_decay^i (Ross
  et al.'s schedule), chosen per block of ``mix_block_steps`` control steps (a switch every
  1 ms would shake the spools with the two controllers' difference); iteration 0 is the
  oracle alone.
- **Episodes**: the training distribution (randomized plants, every reference kind in turn),
  reset seeds ``300000 + 10000 seed + k``: disjoint from the training streams, the tuners'
  (0-23), validation's (5000-5047) and the suites'.

    python -m pneumatic_gym.rl.dagger runs/dagger_s1 --seed 1 --workers 2
    python -m pneumatic_gym.rl.dagger runs/dagger_s1_it6 --seed 1 --workers 2 --iterations 6 --resume runs/dagger_s1
"""

from __future__ import annotations

import csv
import io
import json
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pneumatic_gym import cli

from .residual import combine

SEED_BASE = 300_000
"""First reset seed of the collection episodes (per training seed: + SEED_BLOCK seed)."""
SEED_BLOCK = 10_000


@dataclass
class Args:
    """DAgger from the oracle into a residual policy on the cascade (one run folder)."""

    out: str = field(default="", metadata=cli.POSITIONAL)
    """the run folder to create (must not exist)"""
    env_id: str = "ServoPneumatic-v0"
    seed: int = 1
    """seeds the episodes, the mixing draws, the oracle's sampling and the network"""
    env_kwargs: str = '{"randomize": true}'
    """JSON: the training distribution's env kwargs (e.g. {"randomize": true, "nominal_params": "rig", "ranges": "rig"})"""
    base: str = "cascade"
    """the baseline under the student and under the oracle (cascade or cascade_rig)"""
    scale: float = 2.0
    """residual scale s: the env gets clip(a_base + s u, -1, 1), u in [-1, 1]"""
    iterations: int = 4
    """DAgger iterations (iteration 0: the oracle drives)"""
    episodes: int = 40
    """collection episodes per iteration"""
    n_steps: int = 2000
    """control steps per collection episode"""
    beta_decay: float = 0.5
    """the oracle drives a block with probability beta_decay ** iteration"""
    mix_block_steps: int = 50
    """control steps per mixing block"""
    oracle: str = '{"samples": 8, "horizon_steps": 30, "knot_steps": 5, "tail_steps": 100, "update": "best", "bang_steps": [10, 30], "replan_steps": 4}'
    """JSON: OracleSettings of the teacher (base and the force task's gap cost are set from base and env_id)"""
    net_arch: str = "256,256"
    """hidden layers of the student's policy network"""
    fit_steps: int = 3000
    """Adam steps per fit (from scratch on all labels so far)"""
    batch_size: int = 4096
    learning_rate: float = 1e-3
    """initial Adam step (cosine-annealed to a tenth)"""
    workers: int = 1
    """collection processes (episodes are split among them)"""
    validation_episodes: int = 48
    """validation episodes scored after each fit (reset seeds 5000-...; 0: none)"""
    resume: str = ""
    """a DAgger run folder to continue (same settings, fewer iterations done): its labels and rows are copied, its
    last student drives the next collection; the new folder then holds what an uninterrupted run would"""


SMOKE = {
    "iterations": 1,
    "episodes": 2,
    "n_steps": 30,
    "fit_steps": 20,
    "batch_size": 32,
    "validation_episodes": 0,
    "oracle": '{"samples": 4, "horizon_steps": 5, "knot_steps": 5}',
}
"""A run of seconds (tests and a first try): every stage, no useful student."""


def beta(iteration: int, decay: float) -> float:
    """Probability that the oracle drives a block in ``iteration`` (1 at iteration 0)."""
    return float(decay**iteration)


def residual_target(a_base: np.ndarray, a_oracle: np.ndarray, scale: float) -> np.ndarray:
    """The residual u in [-1, 1] that makes clip(a_base + scale u) closest to ``a_oracle``
    (exact whenever |a_oracle - a_base| <= scale)."""
    return np.clip((np.asarray(a_oracle) - np.asarray(a_base)) / scale, -1.0, 1.0)


class Collector:
    """An agent for :func:`~pneumatic_gym.benchmark.rollout.rollout` that records, every
    control step and for every env, the observation, the base's action and the oracle's
    action, and applies the oracle's or the student's in blocks."""

    def __init__(
        self,
        envs,
        base_agent,
        oracle_agent,
        student=None,
        scale: float = 2.0,
        beta_: float = 1.0,
        block: int = 50,
        seed: int = 0,
    ):
        if student is None and beta_ < 1.0:
            raise ValueError(f"beta = {beta_}: without a student the oracle must drive (beta 1)")
        self.base, self.oracle, self.student = base_agent, oracle_agent, student
        self.scale, self.beta, self.block = float(scale), float(beta_), int(block)
        self.rng = np.random.default_rng(seed)
        self.n = len(envs)
        self.obs: list[np.ndarray] = []
        self.a_base: list[np.ndarray] = []
        self.a_oracle: list[np.ndarray] = []
        self.applied: list[np.ndarray] = []
        self.driver: list[np.ndarray] = []
        self.count = np.zeros(self.n, dtype=np.int64)
        self.by_oracle = np.ones(self.n, dtype=bool)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32).reshape(self.n, -1)
        start = np.ones(self.n, bool) if episode_start is None else np.asarray(episode_start, bool).reshape(self.n)
        self.count[start] = 0
        a_b, _ = self.base.predict(obs, episode_start=start)
        a_o, _ = self.oracle.predict(obs, episode_start=start)
        a_b, a_o = np.asarray(a_b, np.float32).reshape(self.n, 2), np.asarray(a_o, np.float32).reshape(self.n, 2)
        act = a_o.copy()
        if self.student is not None:
            new = self.count % self.block == 0
            self.by_oracle[new] = self.rng.random(int(new.sum())) < self.beta
            u, _ = self.student.predict(obs, deterministic=True)
            a_s = combine(a_b, np.clip(np.asarray(u, np.float32).reshape(self.n, 2), -1, 1), self.scale)
            act = np.where(self.by_oracle[:, None], a_o, a_s)
        self.count += 1
        self.obs.append(obs.copy())
        self.a_base.append(a_b)
        self.a_oracle.append(a_o)
        self.applied.append(act)
        self.driver.append(self.by_oracle[:, None].copy())
        return act, None

    def samples(self, lengths) -> dict[str, np.ndarray]:
        """The recorded rows of each env's first ``lengths[i]`` steps (an env that faulted
        stops being stepped; its later rows are dropped), flattened over envs and steps;
        ``driver[:, 0]``: the oracle drove that step."""
        out = {}
        for key in ("obs", "a_base", "a_oracle", "applied", "driver"):
            arr = np.stack(getattr(self, key), axis=1)  # [env, step, dim]
            out[key] = np.concatenate([arr[i, : int(n)] for i, n in enumerate(lengths)])
        return out


def collection_seeds(seed: int, iteration: int, episodes: int) -> list[int]:
    """Reset seeds of one iteration's collection episodes (a training seed's block holds
    ``SEED_BLOCK`` episodes, so seeds never share one)."""
    if (iteration + 1) * episodes > SEED_BLOCK:
        raise ValueError(
            f"iterations x episodes = {(iteration + 1) * episodes}: at most {SEED_BLOCK} per training seed"
        )
    first = SEED_BASE + SEED_BLOCK * seed + iteration * episodes
    return list(range(first, first + episodes))


def _oracle_settings(args_oracle: dict, base: str, env_id: str):
    from pneumatic_gym.control.oracle import OracleSettings
    from pneumatic_gym.envs import task_of

    d = dict(args_oracle)
    d["bang_steps"] = tuple(d.get("bang_steps", ()))
    d.setdefault("base", base)
    if task_of(env_id) == "force":
        d.setdefault("gap_cost", True)
        d.setdefault("error_scale", 0.3)
    return OracleSettings(**d)


def collect(job: dict) -> dict[str, np.ndarray]:
    """One worker's share: its episodes rolled out with the oracle labelling (a picklable job)."""
    import gymnasium as gym
    import torch

    import pneumatic_gym  # noqa: F401
    from pneumatic_gym.benchmark.rollout import kinds_in_turn, rollout
    from pneumatic_gym.control.oracle import OracleAgent

    from .loading import load_run
    from .residual import nominal_base

    torch.set_num_threads(1)
    env_id, kw = job["env_id"], job["env_kwargs"]
    episodes = kinds_in_turn(job["seeds"], kw)
    envs = [gym.make(env_id, **ep.env_kwargs) for ep in episodes]
    try:
        base = nominal_base(env_id, job["base"], job["gains"], kw.get("nominal_params"))
        oracle = OracleAgent(
            envs, _oracle_settings(job["oracle"], job["base"], env_id), seeds=job["seeds"], env_id=env_id
        )
        student = None if job["student"] is None else _student_network(load_run(job["student"]).agent)
        col = Collector(envs, base, oracle, student, job["scale"], job["beta"], job["block"], seed=job["seeds"][0])
        traces = rollout(col, env_id, episodes, job["n_steps"], envs=envs)
    finally:
        for e in envs:
            e.close()
    out = col.samples([len(t["x_m"]) for t in traces])
    out["faults"] = np.array([bool(t["fault"]) for t in traces])
    return out


def _student_network(agent):
    """The network of a loaded student (a ResidualAgent): the collector adds the base itself."""
    from .residual import ResidualAgent

    if not isinstance(agent, ResidualAgent):
        raise TypeError(f"a DAgger student is a residual policy, got {type(agent).__name__}")
    return agent.policy


def fit(data: dict[str, np.ndarray], scale: float, net_arch: list[int], steps: int, batch: int, lr: float, seed: int):
    """Fit the student's network to the labels; returns (actor weights' policy, obs mean,
    obs var, held-out applied-action RMSE). The policy is an SB3 ActorCriticPolicy."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # two threads beside the collectors run 10x slower than one (measured)
    try:
        return _fit(torch, data, scale, net_arch, steps, batch, lr, seed)
    finally:
        torch.set_num_threads(threads)


def _fit(torch, data, scale, net_arch, steps, batch, lr, seed):
    obs = data["obs"].astype(np.float64)
    mean, var = obs.mean(0), obs.var(0) + 1e-8
    x = np.clip((obs - mean) / np.sqrt(var), -10.0, 10.0).astype(np.float32)  # VecNormalize's transform
    rng = np.random.default_rng(seed)
    idx = rng.permutation(len(x))
    n_val = max(1, len(x) // 20)
    val, tr = idx[:n_val], idx[n_val:]
    tx = [torch.as_tensor(a) for a in (x, data["a_base"].astype(np.float32), data["a_oracle"].astype(np.float32))]
    torch.manual_seed(seed)
    policy = _policy(x.shape[1], net_arch, lr)
    params = list(policy.mlp_extractor.policy_net.parameters()) + list(policy.action_net.parameters())
    opt = torch.optim.Adam(params, lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps, eta_min=lr / 10)

    def loss_of(ix):
        xb, ab, ao = (t[ix] for t in tx)
        u = policy.action_net(policy.mlp_extractor.forward_actor(xb))
        applied = torch.clamp(ab + scale * torch.clamp(u, -1, 1), -1, 1)
        return torch.mean((applied - ao) ** 2), torch.mean(torch.relu(u.abs() - 1) ** 2)

    for _ in range(steps):
        ix = torch.as_tensor(tr[rng.integers(0, len(tr), size=batch)])  # with replacement: O(batch) a step
        mse, excess = loss_of(ix)
        opt.zero_grad()
        (mse + 0.1 * excess).backward()
        opt.step()
        sched.step()
    with torch.no_grad():
        held = float(torch.sqrt(loss_of(torch.as_tensor(val))[0]))
    return policy, mean, var, held


def _policy(n_obs: int, net_arch: list[int], lr: float):
    import gymnasium as gym
    import torch
    from stable_baselines3.common.policies import ActorCriticPolicy

    space = gym.spaces.Box(-np.inf, np.inf, (n_obs,), np.float32)
    act = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    return ActorCriticPolicy(
        space,
        act,
        lambda _: lr,
        net_arch=dict(pi=list(net_arch), vf=[64, 64]),
        activation_fn=torch.nn.Tanh,
        log_std_init=-3.0,
    )


def save_student(run: Path, env_id: str, policy, mean, var, cfg: dict, sb3_kwargs: dict) -> None:
    """The student as a loadable policy folder: a PPO model.zip (its policy the fitted one),
    vecnormalize.pkl (the labels' observation statistics, frozen) and config.yaml."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import pneumatic_gym  # noqa: F401

    from ..atomic import atomic_path
    from .training import atomic_save, write_config

    venv = DummyVecEnv([lambda: gym.make(env_id)])
    model = PPO("MlpPolicy", venv, policy_kwargs=sb3_kwargs, seed=0, device="cpu")
    model.policy.load_state_dict(policy.state_dict())
    norm = VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=10.0)
    rms = norm.obs_rms
    assert not isinstance(rms, dict)  # a Box observation: one RunningMeanStd
    rms.mean, rms.var, rms.count = mean, var, 1e9
    norm.training = False
    atomic_save(model, run / "model.zip")
    with atomic_path(run / "vecnormalize.pkl") as tmp:
        norm.save(str(tmp))
    venv.close()
    write_config(run, cfg)


RESUME_SAME = (
    "env_id", "seed", "env_kwargs", "base", "scale", "episodes", "n_steps", "beta_decay", "mix_block_steps",
    "oracle", "net_arch", "fit_steps", "batch_size", "learning_rate", "workers",
)  # fmt: skip
"""Settings a resumed run must share with its source (workers too: it splits the episodes, and each
share's first seed seeds its mixing draws)."""


def resume_point(args: Args) -> tuple[int, list[Path], list[list[str]]]:
    """(iterations done, their label files, their dagger.csv rows) of ``args.resume``; (0, [], [])
    without one. Refuses, by name, a source that is not a DAgger run of the same settings."""
    if not args.resume:
        return 0, [], []
    from .training import read_config

    src = Path(args.resume)
    cfg = read_config(src)
    if cfg["args"].get("trainer") != "dagger":
        raise ValueError(f"resume: {src} is not a DAgger run (trainer {cfg['args'].get('trainer')!r})")
    mine = asdict(args)
    for key in RESUME_SAME:
        if cfg["args"].get(key) != mine[key]:
            raise ValueError(f"resume: {key} = {mine[key]!r} here but {cfg['args'].get(key)!r} in {src}")
    from ..provenance import FINGERPRINT_KEY, simulator_fingerprint

    here = simulator_fingerprint()
    if cfg.get(FINGERPRINT_KEY, here) != here:
        raise ValueError(f"resume: {src} was collected on simulator {cfg[FINGERPRINT_KEY]}, this is {here}")
    done = int(cfg["args"].get("iterations_done", 0))
    if not 1 <= done < args.iterations:
        raise ValueError(f"resume: {src} has {done} iterations done; iterations = {args.iterations} must exceed it")
    files = [src / f"labels-{it}.npz" for it in range(done)]
    missing = [f.name for f in files if not f.exists()]
    if missing:
        raise FileNotFoundError(f"resume: {src} lacks {', '.join(missing)} (runs before labels were kept)")
    rows = list(csv.reader(io.StringIO((src / "dagger.csv").read_text())))[1:]
    if len(rows) != done:
        raise ValueError(f"resume: {src}/dagger.csv has {len(rows)} rows for {done} iterations done")
    return done, files, rows


def _save_labels(path: Path, labels: dict[str, np.ndarray]) -> None:
    from ..atomic import atomic_path

    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **labels)  # type: ignore[arg-type]


def run(args: Args) -> Path:
    """The whole DAgger run into a new folder ``args.out``; returns it."""
    import multiprocessing as mp

    import torch

    from ..atomic import atomic_path, atomic_write_text
    from ..provenance import FINGERPRINT_KEY, simulator_fingerprint
    from ..runs import make_run_dir
    from .hpsearch import VALIDATION, episode_scores, validation_seeds
    from .loading import load_run
    from .residual import freeze_base
    from .training import versions

    if not args.out:
        raise ValueError("out: give the run folder to create")
    for name in ("iterations", "episodes", "n_steps", "mix_block_steps", "fit_steps", "batch_size", "workers"):
        if getattr(args, name) < 1:
            raise ValueError(f"{name} = {getattr(args, name)}: must be >= 1")
    if not 0 < args.scale <= 2:
        raise ValueError(f"scale = {args.scale}: valid (0, 2] (2 reaches every action)")
    collection_seeds(args.seed, args.iterations - 1, args.episodes)  # the seed block holds every iteration
    if not 0 <= args.beta_decay <= 1:
        raise ValueError(f"beta_decay = {args.beta_decay}: valid [0, 1]")
    kw, oracle = json.loads(args.env_kwargs), json.loads(args.oracle)
    _oracle_settings(oracle, args.base, args.env_id)  # bad settings fail before the folder exists
    done, label_files, done_rows = resume_point(args)
    net = [int(v) for v in args.net_arch.split(",") if v.strip()]
    torch.set_num_threads(1)
    run_dir = make_run_dir(args.out)
    residual = freeze_base({"base": args.base, "scale": float(args.scale)}, args.env_id)
    arch = {"net_arch": {"pi": net, "vf": [64, 64]}, "log_std_init": -3.0}
    cfg: dict[str, Any] = {
        "args": {
            "algo": "ppo",
            "env_id": args.env_id,
            "name": run_dir.name,
            "seed": args.seed,
            "trainer": "dagger",
            **{k: v for k, v in asdict(args).items() if k not in ("out", "env_id", "seed")},
        },
        "hyperparams": {
            "env_kwargs": kw,
            "residual": residual,
            "policy": "MlpPolicy",
            "policy_kwargs": {**arch, "activation_fn": "tanh"},
        },
        "versions": versions(),
        FINGERPRINT_KEY: simulator_fingerprint(),  # evaluate.py warns when the simulator changed since
    }
    sb3_kwargs = {**arch, "activation_fn": torch.nn.Tanh}
    val_eps = []
    if args.validation_episodes:
        from pneumatic_gym.benchmark.rollout import kinds_in_turn

        val_eps = kinds_in_turn(validation_seeds({**VALIDATION, "episodes": args.validation_episodes}), {**kw})
    data: dict[str, list] = {k: [] for k in ("obs", "a_base", "a_oracle")}
    rows: list[list] = [
        [
            "iteration",
            "beta",
            "samples",
            "faults",
            "collect_s",
            "fit_s",
            "heldout_action_rmse",
            "val_itae",
            "val_rmse",
            "val_faults",
        ]
    ]
    for it, path in enumerate(label_files):  # a resumed run: the source's iterations, as they were
        with np.load(path) as z:
            for k in data:
                data[k].append(z[k])
        with atomic_path(run_dir / path.name) as tmp:
            shutil.copyfile(path, tmp)  # the file as it is, not recompressed
        rows.append(done_rows[it])
    ctx = mp.get_context("spawn")
    with ctx.Pool(args.workers) as pool:
        for it in range(done, args.iterations):
            seeds = collection_seeds(args.seed, it, args.episodes)
            b = 1.0 if it == 0 else beta(it, args.beta_decay)
            student = None if it == 0 else str(run_dir if it > done else args.resume)
            jobs = [
                {
                    "env_id": args.env_id,
                    "env_kwargs": kw,
                    "base": args.base,
                    "gains": residual["gains"],
                    "oracle": oracle,
                    "student": student,
                    "scale": args.scale,
                    "beta": b,
                    "block": args.mix_block_steps,
                    "n_steps": args.n_steps,
                    "seeds": chunk,
                }
                for chunk in (list(c) for c in np.array_split(np.array(seeds), args.workers))
                if chunk
            ]
            t0 = time.time()
            parts = pool.map(collect, jobs)
            t_collect = time.time() - t0
            for p in parts:
                for k in data:
                    data[k].append(p[k])
            faults = int(sum(p["faults"].sum() for p in parts))
            labels = {k: np.concatenate([p[k] for p in parts]) for k in (*data, "applied", "driver")}
            _save_labels(run_dir / f"labels-{it}.npz", labels)  # kept: refits and resumes need no new rollouts
            merged = {k: np.concatenate(v) for k, v in data.items()}
            t0 = time.time()
            policy, mean, var, held = fit(
                merged, args.scale, net, args.fit_steps, args.batch_size, args.learning_rate, args.seed * 100 + it
            )
            t_fit = time.time() - t0
            cfg["args"]["iterations_done"] = it + 1
            save_student(run_dir, args.env_id, policy, mean, var, cfg, sb3_kwargs)
            score = {"itae": float("nan"), "rmse": float("nan"), "faults": float("nan")}
            if val_eps:
                score = episode_scores(load_run(run_dir).agent, args.env_id, val_eps, args.n_steps)
            rows.append(
                [
                    it,
                    b,
                    len(merged["obs"]),
                    faults,
                    round(t_collect, 1),
                    round(t_fit, 1),
                    f"{held:.4g}",
                    f"{score['itae']:.6g}",
                    f"{score['rmse']:.6g}",
                    f"{score['faults']:.0f}",
                ]
            )
            buf = io.StringIO()
            csv.writer(buf).writerows(rows)
            atomic_write_text(run_dir / "dagger.csv", buf.getvalue())
            print(",".join(str(v) for v in rows[-1]), flush=True)
    return run_dir


def main(argv=None) -> Path:
    return run(cli.parse(Args, argv, description=__doc__, prog="python -m pneumatic_gym.rl.dagger"))


if __name__ == "__main__":
    main()
