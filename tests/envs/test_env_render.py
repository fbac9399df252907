"""Rendering: rgb_array frames, RecordVideo when moviepy is installed."""

import importlib.util

import gymnasium as gym
import numpy as np
import pytest
from conftest import mp4_seconds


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


def test_rgb_array_list_keeps_a_frame_every_k_steps_at_its_fps():
    """rgb_array_list: a frame every k steps and render_fps = 1 / (k control_dt_s): the frames of
    a 2 s episode hold 2 s of video."""
    env = gym.make("ServoPneumatic-v0", render_mode="rgb_array_list", max_episode_steps=2000)
    u = env.unwrapped
    assert u.render_every_steps == 20 and env.metadata["render_fps"] == pytest.approx(1 / (20 * u.control_dt_s))
    env.reset(seed=0)
    for _ in range(2000):
        env.step(np.array([0.4, -0.4], np.float32))
    frames = env.render()
    assert len(frames) == 2000 // 20 + 1 and env.render() == []  # the reset frame + one per 20 steps
    assert len(frames) / env.metadata["render_fps"] == pytest.approx(2.0, abs=0.03)
    env.close()


def test_rgb_array_frame_is_redrawn_every_k_steps():
    """A recorder takes a frame per step; the env draws a new one every render_every_steps."""
    env = gym.make("ServoPneumatic-v0", render_mode="rgb_array")
    k = env.unwrapped.render_every_steps
    env.reset(seed=0)
    frames = [env.render()]
    for _ in range(2 * k):
        env.step(np.array([0.8, -0.8], np.float32))
        frames.append(env.render())
    drawn_at = [j for j, f in enumerate(frames) if j == 0 or f is not frames[j - 1]]
    assert drawn_at == [0, k, 2 * k]
    assert not np.array_equal(frames[0], frames[k])
    assert not frames[0].flags.writeable  # shared by the repeated frames
    env.reset(seed=1)
    assert env.render() is not frames[-1]  # a new episode starts with a new frame
    env.close()


@pytest.mark.skipif(importlib.util.find_spec("moviepy") is None, reason="moviepy not installed")
@pytest.mark.parametrize("mode", ["rgb_array", "rgb_array_list"])
def test_record_video_plays_in_real_time(tmp_path, mode):
    """RecordVideo's mp4 of a 0.2 s episode (200 steps of 1 ms) lasts 0.2 s, in both modes."""
    from gymnasium.wrappers import RecordVideo

    steps = 200
    env = RecordVideo(gym.make("ServoPneumatic-v0", render_mode=mode, max_episode_steps=steps), str(tmp_path))
    env.reset(seed=0)
    for _ in range(steps):
        env.step(np.zeros(2, np.float32))
    env.close()
    simulated = steps * env.unwrapped.control_dt_s
    assert mp4_seconds(tmp_path) == pytest.approx(simulated, rel=0.05)


@pytest.mark.parametrize("env_id", ["ServoPneumatic-v0", "ServoPneumaticForce-v0"])
def test_reference_marker_and_wall_stay_clear_of_the_status_text(env_id):
    """The marker (and the force task's wall) move across the drawing; the text must not be crossed."""
    env = gym.make(env_id, render_mode="rgb_array", randomize=False)
    u = env.unwrapped
    spec = u.spec_task
    if spec.task == "position":  # the marker sits at the reference: sweep the usable stroke
        lo, hi = spec.ref_range
        cases = [{"reference": {"values": [r]}} for r in np.linspace(lo, hi, 7)]
    else:  # marker and wall sit at the contact: sweep its randomization range
        c = spec.ranges.contact_position_m[1]
        cases = [{"params": {"contact_position_m": spec.contact_position_m + d}} for d in np.linspace(-c, c, 5)]
    for options in cases:
        env.reset(seed=0, options=options)
        env.render()
        r = u._renderer
        rr = r.fig.canvas.get_renderer()
        half_lw = r.ref_mark.get_linewidth() * r.fig.dpi / 72 / 2
        movers = [r.ref_mark.get_window_extent(rr).padded(half_lw)]
        if spec.task == "force":
            movers.append(r.wall.get_window_extent(rr))
        for text in (r.label, r.txt):
            box = text.get_window_extent(rr)
            assert not any(box.overlaps(m) for m in movers), (options, text.get_text())
    env.close()
