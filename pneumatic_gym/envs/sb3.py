"""Stable-Baselines3 ``VecEnv`` over the native batched env (no per-env Python objects).

SB3 expects same-step autoreset: when sub-env i ends, the returned observation is already
the first one of its next episode, ``infos[i]["terminal_observation"]`` holds the last one
and ``infos[i]["TimeLimit.truncated"]`` says whether the time limit (not a fault) ended it.
Seeds set by ``seed(s)`` reach sub-env i as ``s + i`` at the next ``reset()`` (SB3's rule,
the same as the native env's). Needs ``stable-baselines3`` (``pip install pneumatic_gym[rl]``).
"""
from __future__ import annotations

from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .servo_env import step_info
from .vector_env import ServoPneumaticVectorEnv


class SB3VecEnv(VecEnv):
    """``SB3VecEnv("ServoPneumatic-v0", num_envs=N, **env_kwargs)``; env kwargs as for ``gym.make``."""

    def __init__(self, env_id: str = "ServoPneumatic-v0", num_envs: int = 1, **env_kwargs: Any):
        venv = gym.make_vec(env_id, num_envs=num_envs, autoreset_mode=AutoresetMode.SAME_STEP, **env_kwargs)
        if not isinstance(venv, ServoPneumaticVectorEnv):
            raise ValueError(f"{env_id!r} does not build a ServoPneumaticVectorEnv")
        self.venv = venv
        self._actions = None
        super().__init__(num_envs, venv.single_observation_space, venv.single_action_space)

    # what classical controllers read (obs_layout[key] slices, SI = obs * obs_scale[key])
    obs_layout = property(lambda self: self.venv.obs_layout)
    obs_scale = property(lambda self: self.venv.obs_scale)
    nominal_params = property(lambda self: self.venv.nominal_params)
    control_dt_s = property(lambda self: self.venv.control_dt_s)
    spec_task = property(lambda self: self.venv.spec_task)  # the task spec (preview, current range, task)

    def reset(self):
        seeds = None if all(s is None for s in self._seeds) else [
            s if s is not None else int(np.random.randint(0, 2**31)) for s in self._seeds]
        opts = self._options[0] or None
        obs, _ = self.venv.reset(seed=seeds, options=opts)
        self.reset_infos = [self.venv.reset_info(i) for i in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        rows = self.venv._b.out.tolist()  # rows of ended envs hold their reset values now
        done = term | trunc
        final = iter(info.get("final_info_list", ()))
        infos = []
        for i in range(self.num_envs):
            if done[i]:
                d = next(final)
                d["terminal_observation"] = info["final_obs"][i]
                d["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                self.reset_infos[i] = self.venv.reset_info(i)
            else:
                d = step_info(rows[i])
            infos.append(d)
        return obs, rew.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.venv, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        fn = getattr(self.venv, method_name)
        return [fn(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._get_indices(indices))

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs

    def _get_indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        return [indices] if isinstance(indices, int) else list(indices)


__all__ = ["SB3VecEnv"]
