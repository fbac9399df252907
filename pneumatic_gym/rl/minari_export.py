"""Export rollouts of a benchmark controller as a Minari dataset (offline RL).

    python -m pneumatic_gym.rl.minari_export --controller pid --env-id ServoPneumatic-v0 --episodes 20

The episodes are recorded by Minari's own ``DataCollector`` over ``gym.make(env_id)`` with
every info (the episode's drawn ``params``, ``sensor``, ``reference_kind`` and the per-step
physics), seeded ``seed, seed + 1, ...``. The dataset's metadata names the plant (env id, the
nominal ActuatorParams, randomization on/off, the simulator fingerprint) and the controller
(registry name and its gains). Needs ``pip install pneumatic_gym[minari]``.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass

import gymnasium as gym
import numpy as np

from pneumatic_gym import cli


@dataclass
class Args:
    """Record a classical baseline's episodes as a Minari dataset."""

    controller: str = "pid"
    """baseline registry name (pneumatic_gym/control/baselines.py)"""
    env_id: str = "ServoPneumatic-v0"
    """task: ServoPneumatic-v0 or ServoPneumaticForce-v0"""
    episodes: int = 10
    """episodes to record, reset seeds --seed, --seed + 1, ..."""
    seed: int = 0
    """reset seed of the first episode"""
    dataset_id: str | None = None
    """Minari dataset id (default: pneumatic_gym/<task>/<controller>-v0)"""
    max_episode_steps: int | None = None
    """control steps per episode (default: the registered episode length)"""

    def __post_init__(self):
        from pneumatic_gym.control.baselines import BASELINES
        from pneumatic_gym.envs import ENV_IDS

        if self.controller not in BASELINES:
            raise ValueError(f"--controller {self.controller!r}: valid {list(BASELINES)}")
        if self.env_id not in ENV_IDS:
            raise ValueError(f"--env-id {self.env_id!r}: valid {list(ENV_IDS)}")
        if self.episodes < 1:
            raise ValueError(f"--episodes = {self.episodes}: must be >= 1")
        if self.max_episode_steps is not None and self.max_episode_steps < 1:
            raise ValueError(f"--max-episode-steps = {self.max_episode_steps}: must be >= 1")


def export(
    controller: str,
    env_id: str = "ServoPneumatic-v0",
    episodes: int = 10,
    seed: int = 0,
    dataset_id: str | None = None,
    max_episode_steps: int | None = None,
    **env_kwargs,
):
    """Record ``episodes`` episodes of baseline ``controller`` and create the Minari dataset."""
    import minari
    from minari import DataCollector

    import pneumatic_gym  # noqa: F401  (registers the ids)
    from pneumatic_gym.fingerprint import behaviour_fingerprint

    from ..control.baselines import get

    if episodes < 1:
        raise ValueError(f"episodes = {episodes}: must be >= 1")
    from pneumatic_gym.envs import task_of

    dataset_id = dataset_id or f"pneumatic_gym/{task_of(env_id)}/{controller}-v0"
    if dataset_id in minari.list_local_datasets():  # before recording: Minari would refuse only at the end
        raise FileExistsError(
            f"dataset {dataset_id!r} exists among the local Minari datasets (MINARI_DATASETS_PATH); pass another "
            f"--dataset-id or delete it first (minari delete {dataset_id})"
        )
    base = get(controller)
    gains = base.gains(env_id)
    kw = dict(env_kwargs, **({"max_episode_steps": max_episode_steps} if max_episode_steps else {}))
    env = DataCollector(gym.make(env_id, **kw), record_infos=True)
    policy = base.policy(env, gains)
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        start = np.ones(1, dtype=bool)
        state, done = None, False
        while not done:
            act, state = policy.predict(obs[None], state, start, deterministic=True)
            start[:] = False
            obs, _, term, trunc, _ = env.step(np.asarray(act[0], dtype=np.float32))
            done = term or trunc
    spec = env.unwrapped.spec_task
    plant = {
        "env_id": env_id,
        "task": spec.task,
        "randomize": spec.randomize,
        "nominal_params": spec.nominal_params.to_dict(),
        "simulator_fingerprint": behaviour_fingerprint(),
    }
    ctrl = {
        "name": controller,
        "description": base.description if hasattr(base, "description") else "",
        "gains": asdict(gains) if hasattr(gains, "__dataclass_fields__") else gains,
    }
    ds = env.create_dataset(
        dataset_id=dataset_id,
        algorithm_name=f"baseline:{controller}",
        author="pneumatic_gym",
        code_permalink="pneumatic_gym/rl/minari_export.py",
        description=f"{episodes} episodes of the {controller} baseline on {env_id} (seeds {seed}..{seed + episodes - 1}). "
        f"Plant: {json.dumps(plant)}. Controller: {json.dumps(ctrl)}.",
    )
    env.close()
    # the structured form, for programs (Minari's metadata keys are fixed; the description holds the same)
    ds.storage.update_metadata({"plant": json.dumps(plant), "controller": json.dumps(ctrl)})
    return minari.load_dataset(dataset_id)


def main(argv=None):
    a = cli.parse(Args, argv, description=__doc__, prog="python -m pneumatic_gym.rl.minari_export")
    try:
        ds = export(a.controller, a.env_id, a.episodes, a.seed, a.dataset_id, a.max_episode_steps)
    except FileExistsError as exc:
        raise SystemExit(f"minari_export: error: {exc}") from None
    print(f"{ds.spec.dataset_id}: {ds.total_episodes} episodes, {ds.total_steps} steps")
    return ds


if __name__ == "__main__":
    main()
