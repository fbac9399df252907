"""Load what ``evaluate.py`` can benchmark: ``pid``, a run folder, a checkpoint, a shipped policy.

Every loader returns ``(name, env_id, agent)`` where ``agent.predict(obs, state,
episode_start, deterministic)`` takes raw env observations; an SB3 model is wrapped with the
VecNormalize statistics saved beside it, so evaluation sees exactly what training saw.
"""
from __future__ import annotations

import pickle
from pathlib import Path

import yaml

POLICY_DIR = Path(__file__).resolve().parent / "policies"


class NormalizedModel:
    """An SB3 model behind its (frozen) VecNormalize observation statistics."""

    def __init__(self, model, vecnormalize=None):
        self.model, self.norm = model, vecnormalize

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = observation if self.norm is None else self.norm.normalize_obs(observation)
        return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


def _load_model(model_path: Path, algo: str | None):
    from agents.config import ALGOS, algo_class

    algos = [algo] if algo else list(ALGOS)
    errors = []
    for a in algos:
        try:
            return algo_class(a).load(str(model_path), device="cpu")
        except Exception as exc:  # wrong algorithm class: try the next
            errors.append(f"{a}: {exc}")
    raise ValueError(f"{model_path}: not a loadable SB3 model ({'; '.join(errors)})")


def _load_norm(path: Path):
    if not path.exists():
        return None
    with path.open("rb") as fh:
        norm = pickle.load(fh)
    norm.training = False
    return norm


def load_run(run: Path | str, which: str = "model"):
    """A run folder (``which``: model or best_model) or a shipped policy folder."""
    run = Path(run)
    cfg_path = run / "config.yaml"
    if not cfg_path.exists():
        raise FileNotFoundError(f"{run}: not a run/policy folder (no config.yaml)")
    cfg = yaml.safe_load(cfg_path.read_text())
    try:
        algo, env_id = cfg["args"]["algo"], cfg["args"]["env_id"]
    except (KeyError, TypeError):
        raise ValueError(f"{cfg_path}: missing args.algo / args.env_id") from None
    model_path = run / f"{which}.zip"
    if not model_path.exists():
        ck = run / "checkpoints" / "last.zip"
        if which == "model" and ck.exists():  # an unfinished run: use its checkpoint
            return load_checkpoint(ck, algo, env_id, name=run.name)
        raise FileNotFoundError(f"{model_path} not found")
    norm_name = "vecnormalize.pkl" if which == "model" else "best_vecnormalize.pkl"
    return run.name, env_id, NormalizedModel(_load_model(model_path, algo), _load_norm(run / norm_name))


def load_checkpoint(path: Path | str, algo: str | None = None, env_id: str | None = None, name: str | None = None):
    """A checkpoint zip; its normalizer is ``<stem>_vecnormalize.pkl`` beside it (or the run's)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such checkpoint")
    run = path.parent.parent if path.parent.name == "checkpoints" else path.parent
    if (algo is None or env_id is None) and (run / "config.yaml").exists():
        cfg = yaml.safe_load((run / "config.yaml").read_text())
        algo, env_id = algo or cfg["args"]["algo"], env_id or cfg["args"]["env_id"]
    if env_id is None:
        raise ValueError(f"{path}: cannot tell the env id; no config.yaml in {run}")
    norm = path.with_name(f"{path.stem}_vecnormalize.pkl")
    if not norm.exists():
        norm = run / "vecnormalize.pkl"
    return name or f"{run.name}:{path.stem}", env_id, NormalizedModel(_load_model(path, algo), _load_norm(norm))


def shipped_policies() -> list[Path]:
    """Policy folders committed under agents/policies/ (each a trimmed run folder)."""
    if not POLICY_DIR.exists():
        return []
    return sorted(p for p in POLICY_DIR.iterdir() if (p / "config.yaml").exists() and (p / "model.zip").exists())


def load_agent(spec: str, env_id: str | None = None, pid_gains: Path | str | None = None):
    """``pid`` (needs env_id; gains from ``pid_gains`` or agents/pid_gains.json), a run/policy
    folder, or a checkpoint .zip."""
    if spec == "pid":
        import gymnasium as gym

        from agents.pid import DEFAULT_GAINS_PATH, PIDPolicy, load_gains

        if env_id is None:
            raise ValueError("agent 'pid' needs --env-id")
        gains = load_gains(env_id, pid_gains or DEFAULT_GAINS_PATH)
        env = gym.make(env_id, randomize=False)
        try:
            return "pid", env_id, PIDPolicy.from_env(env, gains)
        finally:
            env.close()
    p = Path(spec)
    if p.is_dir():
        return load_run(p)
    if p.suffix == ".zip":
        return load_checkpoint(p)
    raise ValueError(f"agent {spec!r}: expected 'pid', a run folder (with config.yaml) or a checkpoint .zip")
