"""RL hyperparameters: ``pneumatic_gym/rl/configs/<algo>.yml`` keyed by env id (rl-baselines3-zoo layout).

Each section holds *runner* keys (below) and everything else goes to the SB3 algorithm's
constructor, checked against its signature so that a typo fails before training starts.
"""

from __future__ import annotations

import inspect
import math
from pathlib import Path
from typing import Any

import yaml

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
ALGOS = ("ppo", "sac")

RUNNER_KEYS = {
    "n_envs": "parallel envs of the native batched VecEnv (int >= 1)",
    "total_timesteps": "env steps to train, summed over envs (int >= 1)",
    "policy": "SB3 policy class name, e.g. MlpPolicy, or AsymmetricMlpPolicy (PPO: a critic that also reads "
    "the privileged entries, env_kwargs.include_privileged: true; pneumatic_gym/rl/asymmetric.py)",
    "normalize": "VecNormalize kwargs, e.g. {norm_obs: true, norm_reward: true}",
    "env_kwargs": "keyword arguments of gym.make for the training env",
    "eval_env_kwargs": "overrides of env_kwargs for the periodic evaluation env",
    "critic_burn_in": "env steps at the start of a run during which only the critic learns (int >= 0; "
    "pneumatic_gym/rl/burn_in.py)",
    "residual": "residual RL on a baseline: {base: cascade, scale: (0, 2], optional gate: |error| (m or N) "
    "above which gate_scale (0, 2] applies, hold_steps: policy rate divider} (pneumatic_gym/rl/residual.py); train.py "
    "copies the baseline's tuned gains in as 'gains' and its behaviour hash as 'base_fingerprint'",
}
SMOKE_HYPERPARAMS: dict[str, dict[str, Any]] = {
    "ppo": {
        "n_envs": 2,
        "total_timesteps": 256,
        "policy": "MlpPolicy",
        "normalize": {"norm_obs": True, "norm_reward": True},
        "env_kwargs": {"randomize": True},
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "policy_kwargs": {"net_arch": [16, 16], "activation_fn": "tanh"},
    },
    "sac": {
        "n_envs": 2,
        "total_timesteps": 200,
        "policy": "MlpPolicy",
        "normalize": {"norm_obs": True, "norm_reward": False},
        "env_kwargs": {"randomize": True},
        "buffer_size": 1000,
        "batch_size": 32,
        "learning_starts": 50,
        "policy_kwargs": {"net_arch": [16, 16]},
    },
}
"""Smallest configs that run every code path of a training run in seconds (tests, smoke checks)."""
SMOKE_TRAIN_ARGS = ("--eval-freq", "128", "--eval-episodes", "1", "--checkpoint-freq", "128", "--no-progress-bar")
"""train.py flags that make a smoke run evaluate and checkpoint within its few steps."""
_ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu", "gelu")
NUMERIC_RANGES: dict[str, tuple[float, float, bool, bool, bool]] = {
    # key: (low, high, low open, high open, integer); SB3 accepts these unchecked and trains nonsense
    "gamma": (0.0, 1.0, True, False, False),
    "gae_lambda": (0.0, 1.0, False, False, False),
    "clip_range": (0.0, math.inf, True, True, False),
    "ent_coef": (0.0, math.inf, False, True, False),
    "vf_coef": (0.0, math.inf, False, True, False),
    "max_grad_norm": (0.0, math.inf, True, True, False),
    "tau": (0.0, 1.0, True, False, False),
    "target_kl": (0.0, math.inf, True, True, False),
    "n_steps": (1, math.inf, False, True, True),
    "batch_size": (1, math.inf, False, True, True),
    "n_epochs": (1, math.inf, False, True, True),
    "buffer_size": (1, math.inf, False, True, True),
    "learning_starts": (0, math.inf, False, True, True),
    "train_freq": (1, math.inf, False, True, True),
    "gradient_steps": (-1, math.inf, False, True, True),  # -1: as many as env steps (SB3)
    "sde_sample_freq": (-1, math.inf, False, True, True),  # -1: only at the rollout's start (SB3)
}
"""The valid range of each numeric SB3 argument that a config may set (None: SB3's default)."""
STRING_VALUED = {"ent_coef"}
"""Arguments SB3 also takes as a string (SAC's ``ent_coef: auto``), checked by SB3 itself."""


class ConfigError(ValueError):
    """A config file or field is invalid; the message names the file and the field."""


def algo_class(algo: str):
    from stable_baselines3 import PPO, SAC

    classes = {"ppo": PPO, "sac": SAC}
    if algo not in classes:
        raise ConfigError(f"algo = {algo!r}: valid {sorted(classes)}")
    return classes[algo]


def load_hyperparams(algo: str, env_id: str, config_dir: Path | str = CONFIG_DIR) -> dict[str, Any]:
    """The section ``env_id`` of ``<config_dir>/<algo>.yml``, validated."""
    return load_hyperparams_file(Path(config_dir) / f"{algo}.yml", algo, env_id)


def load_hyperparams_file(path: Path | str, algo: str, env_id: str) -> dict[str, Any]:
    """The section ``env_id`` of the config file ``path`` (any name), validated for ``algo``."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"{path}: no such config file (algo = {algo!r}, valid {list(ALGOS)})")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(data, dict) or env_id not in data:
        ids = sorted(data) if isinstance(data, dict) else []
        raise ConfigError(f"{path}: no section for env id {env_id!r}; sections: {ids}")
    hp = dict(data[env_id] or {})
    validate(hp, algo, where=f"{path}[{env_id}]")
    return hp


def validate(hp: dict[str, Any], algo: str, where: str = "config") -> None:
    """Raise :class:`ConfigError` naming the field and its valid range/set."""
    for key, least in (("n_envs", 1), ("total_timesteps", 1), ("critic_burn_in", 0)):
        v = hp.get(key, 0 if key == "critic_burn_in" else None)  # burn-in is optional
        if not isinstance(v, int) or isinstance(v, bool) or v < least:
            raise ConfigError(f"{where}: {key} = {v!r}; {RUNNER_KEYS[key]}")
    for key in ("normalize", "env_kwargs", "eval_env_kwargs", "policy_kwargs"):
        if key in hp and not isinstance(hp[key], dict):
            raise ConfigError(f"{where}: {key} must be a mapping, got {type(hp[key]).__name__}")
    allowed = set(inspect.signature(algo_class(algo).__init__).parameters) - {"self", "env", "policy"}
    unknown = set(hp) - set(RUNNER_KEYS) - allowed
    if unknown:
        raise ConfigError(
            f"{where}: unknown key(s) {sorted(unknown)}; runner keys {sorted(RUNNER_KEYS)}, "
            f"{algo.upper()} arguments {sorted(allowed)}"
        )
    from .asymmetric import POLICY_NAME

    if hp.get("policy") == POLICY_NAME and (
        algo != "ppo" or not (hp.get("env_kwargs") or {}).get("include_privileged")
    ):
        raise ConfigError(f"{where}: policy {POLICY_NAME} needs algo ppo and env_kwargs.include_privileged: true")
    res = hp.get("residual")
    if res is not None:
        _validate_residual(res, where)
    arch = (hp.get("policy_kwargs") or {}).get("net_arch")
    if arch is not None and not _valid_net_arch(arch):
        raise ConfigError(
            f"{where}: policy_kwargs.net_arch = {arch!r}; a list of layer widths (ints >= 1), e.g. [64, 64], "
            "or {pi: [...], vf: [...]} (SAC: {pi: [...], qf: [...]})"
        )
    act = (hp.get("policy_kwargs") or {}).get("activation_fn")
    if act is not None and act not in _ACTIVATIONS:
        raise ConfigError(f"{where}: policy_kwargs.activation_fn = {act!r}; valid {list(_ACTIVATIONS)}")
    _check_numeric(hp, where)
    if algo == "ppo":  # SB3 only warns, then trains on a truncated mini-batch
        rollout = int(hp.get("n_steps", 2048)) * int(hp["n_envs"])
        batch = hp.get("batch_size", 64)
        if isinstance(batch, int) and batch > rollout:
            raise ConfigError(
                f"{where}: batch_size = {batch} exceeds a rollout of n_steps x n_envs = {rollout} env steps; "
                f"set batch_size <= {rollout} (e.g. --set batch_size={rollout}) or raise n_envs or n_steps"
            )
    lr = hp.get("learning_rate", 1e-3)
    if not isinstance(lr, (int, float)) or not 0 < lr < 1:
        raise ConfigError(f"{where}: learning_rate = {lr!r}; valid (0, 1)")


def _valid_net_arch(arch: Any) -> bool:
    def widths(v: Any) -> bool:
        return isinstance(v, list) and all(isinstance(w, int) and not isinstance(w, bool) and w >= 1 for w in v)

    if isinstance(arch, dict):
        return bool(arch) and set(arch) <= {"pi", "vf", "qf"} and all(widths(v) for v in arch.values())
    return widths(arch)


def _check_numeric(hp: dict[str, Any], where: str) -> None:
    """ConfigError naming the key and its range for a numeric SB3 argument out of :data:`NUMERIC_RANGES`."""
    for key, (lo, hi, lo_open, hi_open, integer) in NUMERIC_RANGES.items():
        v = hp.get(key)
        if v is None or (key in STRING_VALUED and isinstance(v, str)):  # left to SB3 (defaults, SAC's "auto")
            continue
        ok_type = isinstance(v, int) if integer else isinstance(v, (int, float))
        inside = ok_type and not isinstance(v, bool) and math.isfinite(v) or (ok_type and hi == math.inf and v == hi)
        if inside:
            inside = (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
        if not inside:
            rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
            kind = "an integer" if integer else "a number"
            raise ConfigError(f"{where}: {key} = {v!r}; must be {kind} in {rng}")


def _validate_residual(res: Any, where: str) -> None:
    """The ``residual`` section's checks (pneumatic_gym/rl/residual.py)."""
    from ..control.baselines import BASELINES

    if (
        not isinstance(res, dict)
        or res.get("base") not in BASELINES
        or set(res) - {"base", "scale", "gains", "base_fingerprint", "gate", "gate_scale", "hold_steps"}
    ):
        raise ConfigError(f"{where}: residual = {res!r}; {RUNNER_KEYS['residual']}, base in {list(BASELINES)}")
    sc = res.get("scale", 1.0)
    if isinstance(sc, bool) or not isinstance(sc, (int, float)) or not 0 < sc <= 2:
        raise ConfigError(f"{where}: residual.scale = {sc!r}; valid (0, 2]")
    for key, hi in (("gate", math.inf), ("gate_scale", 2.0)):
        v = res.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v <= hi):
            raise ConfigError(f"{where}: residual.{key} = {v!r}; valid (0, {hi}] (task units for the gate: m or N)")
    hs = res.get("hold_steps", 1)
    if isinstance(hs, bool) or not isinstance(hs, int) or not 1 <= hs <= 100:
        raise ConfigError(f"{where}: residual.hold_steps = {hs!r}; valid integers 1 .. 100 (control steps)")
    if "gate_scale" in res and res.get("gate") is None:
        raise ConfigError(f"{where}: residual.gate_scale needs residual.gate (the |error| above which it applies)")


def algo_kwargs(hp: dict[str, Any]) -> dict[str, Any]:
    """The algorithm-constructor part of a section, with activation names turned into classes."""
    import torch.nn as nn

    kw = {k: v for k, v in hp.items() if k not in RUNNER_KEYS}
    pk = dict(kw.get("policy_kwargs") or {})
    if "activation_fn" in pk:
        pk["activation_fn"] = {
            "tanh": nn.Tanh,
            "relu": nn.ReLU,
            "elu": nn.ELU,
            "leaky_relu": nn.LeakyReLU,
            "gelu": nn.GELU,
        }[pk["activation_fn"]]
    if pk:
        kw["policy_kwargs"] = pk
    return kw
