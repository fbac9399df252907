"""Rendering: rgb_array frames, RecordVideo when moviepy is installed."""
import importlib.util

import gymnasium as gym
import numpy as np
import pytest


@pytest.mark.parametrize("env_id", ["ServoPneumatic-v0", "ServoPneumaticForce-v0"])
def test_rgb_array_frames(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    f0 = env.render()
    for _ in range(20):
        env.step(np.array([0.8, -0.8], np.float32))
    f1 = env.render()
    assert f0.dtype == np.uint8 and f0.ndim == 3 and f0.shape[2] == 3 and f0.shape == f1.shape
    assert not np.array_equal(f0, f1)
    assert env.metadata["render_fps"] > 0
    env.close()


def test_human_mode_runs_headless():
    env = gym.make("ServoPneumatic-v0", render_mode="human")
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))
    env.close()


@pytest.mark.skipif(importlib.util.find_spec("moviepy") is None, reason="moviepy not installed")
def test_record_video(tmp_path):
    from gymnasium.wrappers import RecordVideo

    videos = tmp_path / "videos"
    env = RecordVideo(gym.make("ServoPneumatic-v0", render_mode="rgb_array", max_episode_steps=10), str(videos))
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.zeros(2, np.float32))
    env.close()
    assert list(videos.glob("*.mp4"))
