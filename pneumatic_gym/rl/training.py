"""SB3 training on the native batched env: run folders, atomic checkpoints, resume.

A run folder ``runs/<name>/`` holds

| file                      | what                                                         |
|---------------------------|--------------------------------------------------------------|
| config.yaml               | the resolved config: CLI args, hyperparameters, versions      |
| model.zip, vecnormalize.pkl | final model and its observation normalizer                  |
| best_model.zip, best_vecnormalize.pkl | the best model of the periodic evaluations       |
| checkpoints/last*.{zip,pkl}, checkpoints/state.json | newest checkpoint (resume point)   |
| evaluations.csv, tb/      | periodic evaluations (wall_time_s: seconds since the run began), TensorBoard logs |

Every file is written to a temporary name and moved with ``os.replace``, so a run killed at
any moment leaves either the previous or the new file, never half of one (TensorBoard's event
files under tb/ are append-only logs, the one exception). ``--resume`` restores model, optimizer
state, normalizer statistics, SAC's replay buffer and the step count, and drops the evaluation
rows written after that checkpoint (they are made again); the envs start new episodes (seeded
``seed + steps done``). Ctrl-C stops at the next env step and saves a checkpoint.
"""

from __future__ import annotations

import csv
import json
import platform
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pneumatic_gym.atomic import atomic_open, atomic_path, atomic_write_text

from .config import algo_class, algo_kwargs

CHECKPOINT_DIR = "checkpoints"
STATE_FILE = "state.json"
EVAL_SEED_OFFSET = 10_000
"""The periodic evaluation env is seeded ``seed + EVAL_SEED_OFFSET`` (episodes training never sees)."""
EVAL_FILE = "evaluations.csv"
EVAL_COLUMNS = ("timesteps", "mean_reward", "std_reward", "wall_time_s")


class TrainingInterrupted(Exception):
    """Ctrl-C stopped a run; its checkpoint at ``steps`` env steps is saved in ``run``."""

    def __init__(self, run: Path, steps: int):
        super().__init__(f"interrupted at {steps} env steps; checkpoint saved: resume with --resume {run}")
        self.run, self.steps = run, steps


class StopOnSigint:
    """While active (main thread only), the first Ctrl-C asks the run to stop at the next env step
    (SB3 ends ``learn`` when a callback returns False) so that a consistent checkpoint is saved; a
    second Ctrl-C aborts at once."""

    def __init__(self):
        self.requested = False
        self._previous = None

    def _handler(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        print("\ntrain.py: stopping at the next step to save a checkpoint (Ctrl-C again to abort)", flush=True)

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
        return False


def read_evaluation_rows(run: Path) -> list[list[str]]:
    """The rows of the run's evaluations.csv (without its header)."""
    path = run / EVAL_FILE
    if not path.exists():
        return []
    with path.open(newline="") as fh:
        return list(csv.reader(fh))[1:]


def write_evaluation_rows(run: Path, rows: list[list[str]]) -> None:
    """evaluations.csv rewritten whole, atomically (a few hundred rows at most)."""
    with atomic_open(run / EVAL_FILE, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(EVAL_COLUMNS)
        w.writerows(rows)


def trim_evaluations(run: Path, steps: int) -> None:
    """Keep the evaluation rows up to ``steps`` (the checkpoint a resume starts from): rows a killed
    run wrote after its last checkpoint are made again by the resumed run, not duplicated."""
    rows = read_evaluation_rows(run)
    kept = [r for r in rows if int(float(r[0])) <= steps]
    if len(kept) != len(rows):
        write_evaluation_rows(run, kept)


def make_vec_env(env_id: str, n_envs: int, seed: int, env_kwargs: dict | None = None, residual: dict | None = None):
    """SB3 VecEnv over the package's native batched env (one numba call per batch step)."""
    from stable_baselines3.common.vec_env import VecMonitor

    import pneumatic_gym  # noqa: F401  (registers the ids)
    from pneumatic_gym.envs.sb3 import SB3VecEnv

    kw = {"parallel": False, **(env_kwargs or {})}  # one core: numba's parallel launch costs more than it saves
    sb3_env = SB3VecEnv(env_id, num_envs=n_envs, **kw)
    sb3_env.seed(seed)  # sub-env i gets seed + i at the first reset
    venv = VecMonitor(sb3_env)  # episode returns/lengths for the logs and evaluate_policy
    if residual:
        from .residual import mix_of, residual_vec_env

        venv = residual_vec_env(venv, residual["base"], residual["gains"], *mix_of(residual))
    return venv


def atomic_save(obj, path: Path) -> None:
    """``obj.save`` (SB3 model or VecNormalize) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        obj.save(str(tmp))


def atomic_save_replay_buffer(model, path: Path) -> None:
    with atomic_path(path) as tmp:
        model.save_replay_buffer(str(tmp))


def versions() -> dict[str, str]:
    import gymnasium
    import stable_baselines3
    import torch

    import pneumatic_gym

    return {
        "python": platform.python_version(),
        "pneumatic_gym": pneumatic_gym.__version__,
        "gymnasium": gymnasium.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": str(torch.__version__),
        "numpy": str(np.__version__),
    }


def _callbacks(run: Path, eval_env, eval_freq: int, eval_episodes: int, checkpoint_freq: int, stop: StopOnSigint):
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import sync_envs_normalization

    class RunCallback(BaseCallback):
        """Periodic evaluation (best model kept) and atomic checkpoints, in env steps."""

        def __init__(self):
            super().__init__()
            self.best = -np.inf
            self.last_eval = self.last_ckpt = 0

        def _on_training_start(self):
            self.last_eval = self.last_ckpt = self.num_timesteps
            state = _read_state(run)
            self.t0 = time.monotonic()  # evaluations.csv's wall_time_s: seconds since the run began
            if state:
                self.best = state.get("best_mean_reward", -np.inf)
                self.t0 -= float(state.get("elapsed_s", 0.0))

        def elapsed_s(self) -> float:
            return time.monotonic() - self.t0

        def _on_step(self) -> bool:
            if stop.requested:
                return False
            if eval_freq and self.num_timesteps - self.last_eval >= eval_freq:
                self.last_eval = self.num_timesteps
                self._evaluate()
            if checkpoint_freq and self.num_timesteps - self.last_ckpt >= checkpoint_freq:
                self.last_ckpt = self.num_timesteps
                save_checkpoint(run, self.model, self.best, self.elapsed_s())
            return True

        def _evaluate(self):
            sync_envs_normalization(self.training_env, eval_env)
            mean, std = evaluate_policy(self.model, eval_env, n_eval_episodes=eval_episodes, deterministic=True)
            self.logger.record("eval/mean_reward", mean)
            row = [str(self.num_timesteps), f"{mean:.6g}", f"{std:.6g}", f"{self.elapsed_s():.1f}"]
            write_evaluation_rows(run, [*read_evaluation_rows(run), row])
            if mean > self.best:
                self.best = mean
                atomic_save(self.model, run / "best_model.zip")
                atomic_save(self.training_env, run / "best_vecnormalize.pkl")

    return RunCallback()


class RunFolderError(ValueError):
    """A run folder whose checkpoint cannot be resumed (damaged or incomplete)."""


def steps_done(run: Path) -> int | None:
    """Env steps of the run's newest checkpoint (None: no checkpoint yet)."""
    state = _read_state(Path(run))
    return None if state is None else int(state["num_timesteps"])


def _read_state(run: Path) -> dict | None:
    """The resume point, or None; a damaged state.json is a clear ValueError."""
    path = run / CHECKPOINT_DIR / STATE_FILE
    if not path.exists():
        return None
    try:
        state = json.loads(path.read_text())
        int(state["num_timesteps"])
    except (ValueError, KeyError, TypeError) as exc:
        raise RunFolderError(
            f"{path}: damaged checkpoint state ({exc}); delete {path.parent} to restart the run from scratch"
        ) from exc
    return state


def save_checkpoint(run: Path, model, best: float, elapsed_s: float = 0.0) -> None:
    """Model, normalizer (and SAC's replay buffer), then state.json last: state.json only
    ever names a complete checkpoint."""
    d = run / CHECKPOINT_DIR
    d.mkdir(exist_ok=True)
    atomic_save(model, d / "last.zip")
    atomic_save(model.get_env(), d / "last_vecnormalize.pkl")
    if hasattr(model, "replay_buffer") and model.replay_buffer is not None:
        atomic_save_replay_buffer(model, d / "last_replay_buffer.pkl")
    atomic_write_text(
        d / STATE_FILE,
        json.dumps(
            {
                "num_timesteps": int(model.num_timesteps),
                "best_mean_reward": float(best),
                "elapsed_s": float(elapsed_s),
                "time": time.strftime("%Y-%m-%dT%H:%M:%S"),
            }
        ),
    )


def train(
    cfg: dict[str, Any], run: Path, resume: bool = False, progress_bar: bool = True, extra_callbacks: tuple = ()
) -> Path:
    """Train per the resolved config ``cfg`` (see train.py) into ``run``; returns model path.
    ``extra_callbacks``: SB3 callbacks run after the run's own (e.g. pneumatic_gym/rl/hpsearch.py's
    validation reports to Ray Tune)."""
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(int(cfg["args"]["torch_threads"]))
    args, hp = cfg["args"], cfg["hyperparams"]
    algo = algo_class(args["algo"])
    env_id, seed = args["env_id"], int(args["seed"])
    run.mkdir(parents=True, exist_ok=True)
    (run / "tb").mkdir(exist_ok=True)
    venv = make_vec_env(env_id, hp["n_envs"], seed, hp.get("env_kwargs"), hp.get("residual"))
    eval_kwargs = {**(hp.get("env_kwargs") or {}), **(hp.get("eval_env_kwargs") or {})}
    eval_env = make_vec_env(env_id, 1, seed + EVAL_SEED_OFFSET, eval_kwargs, hp.get("residual"))  # unseen episodes
    norm = dict(hp.get("normalize") or {})
    state = _read_state(run) if resume else None
    if state:
        ck = run / CHECKPOINT_DIR
        try:
            venv = VecNormalize.load(str(ck / "last_vecnormalize.pkl"), venv)
            model = algo.load(str(ck / "last.zip"), env=venv, tensorboard_log=str(run / "tb"), device="cpu")
            if (ck / "last_replay_buffer.pkl").exists():
                model.load_replay_buffer(str(ck / "last_replay_buffer.pkl"))
        except Exception as exc:  # truncated zip/pickle, wrong algorithm, missing file
            raise RunFolderError(
                f"{ck}: cannot load the checkpoint ({type(exc).__name__}: {exc}); "
                f"delete {ck} to restart the run from scratch"
            ) from exc
        # the model's own count: a kill between the model file and state.json leaves a model
        # newer than state.json names, and its steps must not be trained twice
        done = max(int(state["num_timesteps"]), int(model.num_timesteps))
        venv.seed(seed + done)  # fresh episodes, not a replay of the first ones
        trim_evaluations(run, done)
    else:
        venv = VecNormalize(venv, gamma=hp.get("gamma", 0.99), **norm)
        from .asymmetric import resolve

        policy, extra = resolve(hp, env_id)
        kw = algo_kwargs(hp)
        if extra:
            kw["policy_kwargs"] = {**kw.get("policy_kwargs", {}), **extra}
        model = algo(policy, venv, seed=seed, verbose=0, device="cpu", tensorboard_log=str(run / "tb"), **kw)
        done = 0
    eval_env = VecNormalize(eval_env, training=False, norm_reward=False, norm_obs=norm.get("norm_obs", True))
    remaining = int(hp["total_timesteps"]) - done
    note = rollout_note(hp, args["algo"], remaining)
    if note:
        print(f"train.py: note: {note}", file=sys.stderr, flush=True)
    if remaining > 0:
        stop = StopOnSigint()
        cb = _callbacks(
            run, eval_env, int(args["eval_freq"]), int(args["eval_episodes"]), int(args["checkpoint_freq"]), stop
        )
        callback = [cb, *extra_callbacks]
        if hp.get("critic_burn_in"):
            from .burn_in import burn_in_callback

            callback.append(burn_in_callback(int(hp["critic_burn_in"])))
        with stop:
            model.learn(
                remaining,
                callback=callback,
                progress_bar=progress_bar,
                reset_num_timesteps=not state,
                tb_log_name="run",
            )
        save_checkpoint(run, model, cb.best, cb.elapsed_s())
        if stop.requested:
            venv.close()
            eval_env.close()
            raise TrainingInterrupted(run, int(model.num_timesteps))
    atomic_save(model, run / "model.zip")
    atomic_save(model.get_env(), run / "vecnormalize.pkl")
    venv.close()
    eval_env.close()
    return run / "model.zip"


def rollout_note(hp: dict[str, Any], algo: str, remaining: int) -> str | None:
    """What PPO really trains when ``remaining`` is not a whole number of rollouts (SB3 collects
    whole rollouts of n_steps x n_envs env steps, so it rounds the budget up), else None."""
    if algo != "ppo" or remaining <= 0:
        return None
    rollout = int(hp.get("n_steps", 2048)) * int(hp["n_envs"])
    trained = -(-remaining // rollout) * rollout
    if trained == remaining:
        return None
    return (
        f"PPO collects whole rollouts of n_steps x n_envs = {rollout} env steps: a budget of {remaining} "
        f"trains {trained} (set total_timesteps to a multiple of {rollout} to train exactly that)"
    )


def write_config(run: Path, cfg: dict[str, Any]) -> None:
    """config.yaml into the (existing) run folder, atomically."""
    atomic_write_text(run / "config.yaml", yaml.safe_dump(cfg, sort_keys=False))


def read_config(run: Path) -> dict[str, Any]:
    """The resolved config of a run folder, with a clear error when it is not one."""
    path = Path(run) / "config.yaml"
    if not path.exists():
        raise FileNotFoundError(f"{run}: not a run folder (no config.yaml); train.py writes one")
    cfg = yaml.safe_load(path.read_text())
    for key in ("args", "hyperparams"):
        if not isinstance(cfg, dict) or key not in cfg:
            raise ValueError(f"{path}: missing section {key!r}; not written by train.py?")
    return cfg
