"""Critic burn-in: only the critic learns until the run has taken the burn-in steps."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.env_util import make_vec_env

from pneumatic_gym.rl.burn_in import actor_parameters, burn_in_callback
from pneumatic_gym.rl.config import ConfigError, validate


class _Reach(gym.Env):
    """Reward -|a - 0.5|: every update of the actor changes it."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        return self.np_random.uniform(-1, 1, 3).astype(np.float32), {}

    def step(self, a):
        return self.np_random.uniform(-1, 1, 3).astype(np.float32), -abs(float(a[0]) - 0.5), False, False, {}


def _copy(params):
    return [p.detach().clone() for p in params]


def _changed(before, after) -> bool:
    return any(not th.equal(a, b) for a, b in zip(before, after))


@pytest.mark.parametrize("algo", [PPO, SAC])
def test_the_actor_stays_put_during_burn_in_and_learns_after(algo):
    kw = {"n_steps": 16, "batch_size": 16} if algo is PPO else {"learning_starts": 0, "batch_size": 16}
    model = algo("MlpPolicy", make_vec_env(_Reach, 1, seed=0), seed=0, device="cpu", **kw)
    actor = actor_parameters(model)
    critic = [p for p in model.policy.parameters() if all(p is not q for q in actor)]
    a0, c0 = _copy(actor), _copy(critic)
    model.learn(32, callback=burn_in_callback(32))
    assert not _changed(a0, actor) and _changed(c0, critic)
    assert all(p.requires_grad for p in actor)  # handed back unfrozen
    model.learn(32, callback=burn_in_callback(32), reset_num_timesteps=False)  # past the burn-in
    assert _changed(a0, actor)


def test_burn_in_config_is_checked():
    ok = {"n_envs": 2, "total_timesteps": 64, "policy": "MlpPolicy"}
    validate({**ok, "critic_burn_in": 1000}, "ppo")
    for bad in (-1, 1.5, True):
        with pytest.raises(ConfigError, match="critic_burn_in"):
            validate({**ok, "critic_burn_in": bad}, "ppo")
