"""Load what ``evaluate.py`` can benchmark: a classical baseline, a run folder, a checkpoint,
a shipped policy or an SB3 ``.zip`` trained elsewhere.

Every loader returns a :class:`Loaded` whose ``agent.predict(obs, state, episode_start,
deterministic)`` takes raw env observations; an SB3 model is wrapped with its VecNormalize
statistics (saved beside it, or given), so evaluation sees exactly what training saw.
"""

from __future__ import annotations

import pickle
from pathlib import Path

import yaml

from pneumatic_gym.benchmark.agent import Loaded
from pneumatic_gym.control.baselines import load_baseline

POLICY_DIR = Path(__file__).resolve().parents[2] / "agents" / "policies"
"""The shipped learned agents: the repository's ``agents/policies/`` (a checkout; the wheel ships no
policies, so :func:`shipped_policies` is empty there and a policy is loaded from its folder)."""


class NormalizedModel:
    """An SB3 model behind its (frozen) VecNormalize observation statistics."""

    def __init__(self, model, vecnormalize=None):
        from .asymmetric import pad_privileged  # here, not per step: predict runs every control step

        self.model, self.norm, self._pad = model, vecnormalize, pad_privileged

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = self._pad(self.model, observation)
        obs = obs if self.norm is None else self.norm.normalize_obs(obs)
        return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)

    @property
    def label_suffix(self) -> str:
        """What the report adds to the model's label (an asymmetric critic's zero padding)."""
        return " (asymmetric critic)" if getattr(self.model.policy, "n_privileged", 0) else ""


def _policy_label(algo: str, model_path: Path, agent: NormalizedModel, vecnormalize=None) -> str:
    """The report's line for a loaded SB3 model (before any residual suffix)."""
    norm = f" + {_shown(Path(vecnormalize))}" if vecnormalize else ""
    return f"{algo.upper()} policy, {_shown(model_path)}{norm}{agent.label_suffix}"


def _shown(path: Path) -> str:
    """``path`` relative to the working directory when below it (shorter report lines)."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _load_model(model_path: Path, algo: str | None):
    from pneumatic_gym.rl.config import ALGOS, algo_class

    algos = [algo] if algo else list(ALGOS)
    errors = []
    for a in algos:
        try:
            return a, algo_class(a).load(str(model_path), device="cpu")
        except Exception as exc:  # wrong algorithm class: try the next
            errors.append(f"{a}: {exc}")
    raise ValueError(f"{model_path}: not a loadable SB3 model ({'; '.join(errors)})")


def _load_norm(path: Path, required: bool = False):
    if not path.exists():
        if required:
            raise FileNotFoundError(f"{path}: no such VecNormalize file")
        return None
    try:
        with path.open("rb") as fh:
            norm = pickle.load(fh)
    except Exception as exc:  # truncated file, other pickle, missing class ...
        raise ValueError(f"{path}: cannot load the VecNormalize pickle ({type(exc).__name__}: {exc})") from None
    if not hasattr(norm, "normalize_obs"):
        raise ValueError(f"{path}: not a VecNormalize pickle (got {type(norm).__name__})")
    norm.training = False
    return norm


def _read_cfg(cfg_path: Path) -> tuple[str, str]:
    cfg = yaml.safe_load(cfg_path.read_text())
    try:
        return cfg["args"]["algo"], cfg["args"]["env_id"]
    except (KeyError, TypeError):
        raise ValueError(f"{cfg_path}: missing args.algo / args.env_id") from None


def _check_obs(model, norm, env_id: str, source: Path) -> None:
    """An outside model must read this task's observation (else predict fails mid-benchmark)."""
    import gymnasium as gym

    env = gym.make(env_id, randomize=False)
    want = tuple(env.observation_space.shape or ())
    env.close()
    got = tuple(getattr(model.observation_space, "shape", ()) or ())
    n_priv = getattr(getattr(model, "policy", None), "n_privileged", 0)  # padded with zeros (asymmetric.py)
    if got != want and got != (want[0] + n_priv,):
        raise ValueError(f"{source}: the model observes shape {got}, {env_id} gives {want}")
    mean = getattr(getattr(norm, "obs_rms", None), "mean", None)
    if mean is not None and tuple(mean.shape) != want:
        raise ValueError(f"{source}: VecNormalize statistics of shape {tuple(mean.shape)}, {env_id} gives {want}")


def load_run(run: Path | str, which: str = "model") -> Loaded:
    """A run folder (``which``: model or best_model) or a shipped policy folder; a residual
    policy's baseline is built as training built it (:func:`_with_residual`)."""
    run = Path(run)
    cfg_path = run / "config.yaml"
    if not cfg_path.exists():
        raise FileNotFoundError(f"{run}: not a run/policy folder (no config.yaml)")
    algo, env_id = _read_cfg(cfg_path)
    model_path = run / f"{which}.zip"
    if not model_path.exists():
        ck = run / "checkpoints" / "last.zip"
        if which == "model" and ck.exists():  # an unfinished run: use its checkpoint
            return load_checkpoint(ck, env_id=env_id, name=run.name)
        raise FileNotFoundError(f"{model_path} not found")
    norm_name = "vecnormalize.pkl" if which == "model" else "best_vecnormalize.pkl"
    _, model = _load_model(model_path, algo)
    agent = NormalizedModel(model, _load_norm(run / norm_name))
    label = _policy_label(algo, model_path, agent)
    agent, label = _with_residual(agent, label, cfg_path, env_id)
    return Loaded(run.name, env_id, agent, "policy", label, cfg_path)


def _with_residual(agent, label: str, cfg_path: Path, env_id: str):
    """Wrap a residual policy (config hyperparams.residual) with the baseline it was trained on:
    its frozen gains, built for the nominal plant of the run's own env_kwargs (the one the
    policy learned its corrections on, whatever plant it is evaluated on)."""
    hp = yaml.safe_load(cfg_path.read_text()).get("hyperparams") or {}
    res = hp.get("residual")
    if not res:
        return agent, label
    from .residual import wrap_residual

    nominal = (hp.get("env_kwargs") or {}).get("nominal_params")
    return wrap_residual(agent, res, env_id, nominal), f"{label} (residual on {res['base']})"


def load_checkpoint(
    path: Path | str,
    env_id: str | None = None,
    name: str | None = None,
    vecnormalize: Path | str | None = None,
) -> Loaded:
    """A checkpoint zip of a run (its normalizer: ``<stem>_vecnormalize.pkl`` beside it, or
    the run's), or an SB3 zip trained outside train.py: then ``env_id`` is required and
    ``vecnormalize`` names its VecNormalize pickle (none: raw observations; a pickle beside
    it is not guessed)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such model file")
    run = path.parent.parent if path.parent.name == "checkpoints" else path.parent
    cfg_path = run / "config.yaml"
    algo = None
    if cfg_path.exists():
        algo, env_id = _read_cfg(cfg_path)  # the task it was trained on (evaluate.py checks --env-id)
    elif env_id is None:
        raise ValueError(f"{path}: cannot tell the env id (no config.yaml in {run}); pass --env-id")
    if vecnormalize is not None:
        norm = _load_norm(Path(vecnormalize), required=True)
    elif cfg_path.exists():  # a run's checkpoint: the normalizer train.py saved with it
        beside = path.with_name(f"{path.stem}_vecnormalize.pkl")
        norm = _load_norm(beside if beside.exists() else run / "vecnormalize.pkl")
    else:  # an outside model: no guessing which pickle belongs to it
        norm = None
    algo, model = _load_model(path, algo)
    if not cfg_path.exists():
        _check_obs(model, norm, env_id, path)
    agent = NormalizedModel(model, norm)
    label = _policy_label(algo, path, agent, vecnormalize)
    if cfg_path.exists():
        agent, label = _with_residual(agent, label, cfg_path, env_id)
    return Loaded(
        name or f"{run.name}:{path.stem}", env_id, agent, "policy", label, cfg_path if cfg_path.exists() else None
    )


def shipped_policies() -> list[Path]:
    """Policy folders committed under agents/policies/ (each a trimmed run folder)."""
    if not POLICY_DIR.exists():
        return []
    return sorted(p for p in POLICY_DIR.iterdir() if (p / "config.yaml").exists() and (p / "model.zip").exists())


def load_agent(
    spec: str,
    env_id: str | None = None,
    gains_dir: Path | str | None = None,
    vecnormalize: Path | str | None = None,
    nominal=None,
) -> Loaded:
    """A baseline name (needs ``env_id``; gains from ``gains_dir``, default pneumatic_gym/control/gains), a
    run/policy folder, or a .zip (a run's checkpoint, or an outside model with ``env_id``);
    baselines are built for the nominal plant ``nominal`` (ActuatorParams or its dict; None:
    the paper preset); a residual policy's baseline for the plant it was trained around."""
    from pneumatic_gym.control.baselines import BASELINES

    if spec in BASELINES:
        if env_id is None:
            raise ValueError(f"agent {spec!r} needs --env-id")
        return load_baseline(spec, env_id, gains_dir, nominal)
    p = Path(spec)
    if p.is_dir():
        return load_run(p)
    if p.suffix == ".zip":
        return load_checkpoint(p, env_id, vecnormalize=vecnormalize)
    raise ValueError(
        f"agent {spec!r}: expected a baseline ({', '.join(BASELINES)}), a run folder (with config.yaml) or a model .zip"
    )
