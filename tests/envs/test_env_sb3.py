"""The Stable-Baselines3 VecEnv adapter: same-step reset, terminal_observation, TimeLimit.truncated."""
import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
from pneumatic_gym.envs.sb3 import SB3VecEnv  # noqa: E402


def test_terminal_observation_and_truncation_flag():
    venv = SB3VecEnv("ServoPneumatic-v0", num_envs=2, max_episode_steps=4)
    venv.seed(5)
    obs = venv.reset()
    single = gym.make("ServoPneumatic-v0", max_episode_steps=4)
    o1, _ = single.reset(seed=6)
    assert np.array_equal(obs[1], o1)
    a = np.full((2, 2), -0.4, np.float32)
    for k in range(4):
        obs, rew, dones, infos = venv.step(a)
        last, r1, *_ = single.step(a[1])
        assert rew[1] == np.float32(r1)
    assert dones.all()
    assert all(i["TimeLimit.truncated"] for i in infos)
    assert np.array_equal(infos[1]["terminal_observation"], last)
    first, _ = single.reset()
    assert np.array_equal(obs[1], first)  # same-step reset
    assert "params" in venv.reset_infos[1]


def test_sb3_algorithm_runs():
    from stable_baselines3 import PPO

    venv = SB3VecEnv("ServoPneumaticForce-v0", num_envs=2, max_episode_steps=20)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, device="cpu", seed=0)
    model.learn(64)
    act, _ = model.predict(venv.reset(), deterministic=True)
    assert act.shape == (2, 2)
