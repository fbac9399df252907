"""Gymnasium environments: ``ServoPneumatic-v0`` (position) and ``ServoPneumaticForce-v0`` (force).

``register_envs()`` runs on ``import pneumatic_gym``; the registration owns the time limit
and the native batched env (``gymnasium.make_vec(id, num_envs=N)``). Without that import,
``gym.make("pneumatic_gym:ServoPneumatic-v0")`` imports the package itself (Gymnasium's
``module:id`` form): Gymnasium 1.x dropped the entry-point plugin discovery of 0.26-0.29, so
no installed metadata can register the bare ids in a fresh interpreter.
"""

from __future__ import annotations

import gymnasium as gym

MAX_EPISODE_STEPS = 2000
"""Registered time limit: 2 s at the default control_dt_s = 1 ms."""

ENV_IDS = {"ServoPneumatic-v0": "position", "ServoPneumaticForce-v0": "force"}
ENTRY_MODULE = "pneumatic_gym.envs.pneumatic_gym"
"""Module of both entry points; its last name is the heading of ``gymnasium.pprint_registry()``."""
"""The registry: every env id and its task (the one place that says which id is which task)."""


def task_of(env_id: str) -> str:
    """``"position"`` or ``"force"`` for a registered id; ValueError naming the valid ids otherwise."""
    try:
        return ENV_IDS[env_id]
    except KeyError:
        raise ValueError(f"env id {env_id!r}: valid {list(ENV_IDS)}") from None


def env_id_of(task: str) -> str:
    """The registered id of ``task`` (``"position"`` or ``"force"``); inverse of :func:`task_of`."""
    for env_id, t in ENV_IDS.items():
        if t == task:
            return env_id
    raise ValueError(f"task {task!r}: valid {sorted(set(ENV_IDS.values()))}")


def control_dt_s(env_id: str) -> float:
    """Control interval [s] of a registered id as registered (what the suite and tuner run at),
    without building an env."""
    from .task import TaskSpec

    task_of(env_id)  # ValueError for an unknown id
    default = TaskSpec.__dataclass_fields__["control_dt_s"].default  # the registration passes only the task
    assert isinstance(default, float)
    return default


def register_envs() -> None:
    """Register both ids (idempotent)."""
    for env_id, task in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=f"{ENTRY_MODULE}:ServoPneumaticEnv",
            vector_entry_point=f"{ENTRY_MODULE}:ServoPneumaticVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs={"task": task},
        )


def __getattr__(name):  # lazy: importing pneumatic_gym must not pull in the env stack
    if name == "ServoPneumaticEnv":
        from .servo_env import ServoPneumaticEnv

        return ServoPneumaticEnv
    if name == "ServoPneumaticVectorEnv":
        from .vector_env import ServoPneumaticVectorEnv

        return ServoPneumaticVectorEnv
    if name == "SB3VecEnv":
        from .sb3 import SB3VecEnv

        return SB3VecEnv
    raise AttributeError(name)


__all__ = [
    "register_envs",
    "ENV_IDS",
    "task_of",
    "env_id_of",
    "control_dt_s",
    "MAX_EPISODE_STEPS",
    "ServoPneumaticEnv",
    "ServoPneumaticVectorEnv",
    "SB3VecEnv",
]
