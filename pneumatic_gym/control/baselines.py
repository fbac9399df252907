"""The registry of classical baselines: what ``evaluate.py`` runs by default and what the
shared tuner (``python -m pneumatic_gym.control.tune``) tunes.

Each controller module defines a frozen gains dataclass, ``SEARCH`` (task -> {field: (log10
lo, log10 hi)} of the tuned fields; the others keep their dataclass defaults) and
``policy_from_env(env, gains)`` returning an agent with SB3's ``predict``. Tuned gains live in
``pneumatic_gym/control/gains/<name>.json`` keyed by env id, with their provenance.
"""

from __future__ import annotations

import importlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pneumatic_gym.benchmark.agent import Loaded

GAINS_DIR = Path(__file__).resolve().parent / "gains"


@dataclass(frozen=True)
class Baseline:
    name: str
    """agent name in reports and gains file stem"""
    module: str
    """module with the gains class, SEARCH and policy_from_env"""
    gains_class: str
    label: str
    """one line for the report: what the controller is"""

    def load_module(self):
        return importlib.import_module(self.module)

    def gains_type(self):
        return getattr(self.load_module(), self.gains_class)

    def search_box(self, task: str) -> dict[str, tuple[float, float]]:
        return dict(self.load_module().SEARCH[task])

    def gains_path(self, gains_dir: Path | str | None = None) -> Path:
        return Path(gains_dir or GAINS_DIR) / f"{self.name}.json"

    def entry(self, env_id: str, gains_dir: Path | str | None = None) -> dict:
        """The tuned entry of ``env_id`` (gains and provenance)."""
        path = self.gains_path(gains_dir)
        if not path.exists():
            raise FileNotFoundError(
                f"{path}: no tuned {self.name} gains; run `python -m pneumatic_gym.control.tune --controller {self.name}`"
            )
        data = json.loads(path.read_text())
        if env_id not in data:
            raise KeyError(f"{path}: no {self.name} gains for {env_id!r}; tuned ids: {sorted(data)}")
        return data[env_id]

    def gains(self, env_id: str, gains_dir: Path | str | None = None):
        return self.gains_type()(**self.entry(env_id, gains_dir)["gains"])

    def has_gains(self, env_id: str, gains_dir: Path | str | None = None) -> bool:
        try:
            self.entry(env_id, gains_dir)
        except (FileNotFoundError, KeyError):
            return False
        return True

    def policy(self, env, gains=None):
        """The controller for ``env`` (tuned gains of its id unless given)."""
        if gains is None:
            from .pid import registered_env_id

            gains = self.gains(registered_env_id(env))
        return self.load_module().policy_from_env(env, gains)


BASELINES = {
    b.name: b
    for b in (
        Baseline(
            "pid",
            "pneumatic_gym.control.pid",
            "PIDGains",
            "PID, antagonistic valves, dead-band compensation; tuned on randomized training plants",
        ),
        Baseline(
            "cascade",
            "pneumatic_gym.control.cascade",
            "CascadeGains",
            "cascaded: outer motion loop (RLS mass scheduling, friction and preview feedforward) "
            "around a pressure/force loop with per-chamber valve inversion; tuned on randomized training plants",
        ),
    )
}
"""Every classical baseline, in report order (the PID first: it is the ratio reference)."""


def get(name: str) -> Baseline:
    try:
        return BASELINES[name]
    except KeyError:
        raise ValueError(f"baseline {name!r}: valid {list(BASELINES)}") from None


def available(env_id: str, gains_dir: Path | str | None = None) -> list[Baseline]:
    """The baselines with tuned gains for ``env_id``, in registry order."""
    return [b for b in BASELINES.values() if b.has_gains(env_id, gains_dir)]


def load_baseline(name: str, env_id: str, gains_dir: Path | str | None = None, nominal=None) -> Loaded:
    """A classical baseline of :data:`BASELINES` with its tuned gains of ``env_id``, built
    for the nominal plant ``nominal`` (its model constants, dead band; None: the paper preset)."""
    import gymnasium as gym

    from pneumatic_gym.benchmark.agent import Loaded

    b = get(name)
    gains = b.gains(env_id, gains_dir)  # FileNotFoundError / KeyError name the gains file
    env = gym.make(env_id, randomize=False, **({} if nominal is None else {"nominal_params": nominal}))
    try:
        return Loaded(name, env_id, b.policy(env, gains), "baseline", b.label)
    finally:
        env.close()
