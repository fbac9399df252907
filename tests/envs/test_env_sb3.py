"""The Stable-Baselines3 VecEnv adapter: same-step reset, terminal_observation, TimeLimit.truncated."""

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
from conftest import mp4_seconds  # noqa: E402

from pneumatic_gym.envs.sb3 import SB3VecEnv  # noqa: E402


def test_terminal_observation_and_truncation_flag():
    venv = SB3VecEnv("ServoPneumatic-v0", num_envs=2, max_episode_steps=4)
    venv.seed(5)
    obs = venv.reset()
    single = gym.make("ServoPneumatic-v0", max_episode_steps=4)
    o1, _ = single.reset(seed=6)
    assert np.array_equal(obs[1], o1)
    a = np.full((2, 2), -0.4, np.float32)
    for _ in range(4):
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


def test_per_env_options_seeds_and_own_generator():
    venv = SB3VecEnv("ServoPneumatic-v0", num_envs=4)
    venv.seed(0)
    venv.set_options([{"params": {"load_mass_kg": m}} for m in (0.1, 0.2, 0.3, 0.4)])
    venv.reset()
    assert [p.load_mass_kg for p in venv.get_attr("params")] == [0.1, 0.2, 0.3, 0.4]
    assert [i["params"]["load_mass_kg"] for i in venv.reset_infos] == [0.1, 0.2, 0.3, 0.4]
    np.random.seed(123)
    state = np.random.get_state()[1].copy()
    venv.seed(None)
    venv.reset()  # no seed: each sub-env continues its own generator, np.random untouched
    assert np.array_equal(np.random.get_state()[1], state)
    a, b = SB3VecEnv("ServoPneumatic-v0", num_envs=2), SB3VecEnv("ServoPneumatic-v0", num_envs=2)
    for v in (a, b):
        v.seed(9)
        v.reset()
    assert np.array_equal(a.reset(), b.reset())  # unseeded resets after a seeded one: reproducible


def test_indices_select_sub_envs():
    venv = SB3VecEnv("ServoPneumatic-v0", num_envs=4)
    venv.seed(1)
    obs = venv.reset()
    assert len(venv.get_attr("params", indices=[1, 3])) == 2
    assert venv.get_attr("params", indices=2)[0] == venv.get_attr("params")[2]
    assert venv.get_attr("nominal_params") == [venv.nominal_params] * 4
    venv.set_attr("tag", "x", indices=[2])
    assert venv.get_attr("tag", indices=[2]) == ["x"]
    with pytest.raises(AttributeError):
        venv.get_attr("tag", indices=[0])  # set on sub-env 2 only
    with pytest.raises(ValueError, match="cannot set"):
        venv.set_attr("nominal_params", None, indices=[0])
    for _ in range(3):
        venv.step(np.full((4, 2), 0.5, np.float32))
    moved = venv.venv._b.states.copy()
    ((o0, info0),) = venv.env_method("reset", indices=[0], seed=11)
    single, _ = gym.make("ServoPneumatic-v0").reset(seed=11)
    assert np.array_equal(o0, single) and venv.reset_infos[0]["params"] == info0["params"]
    assert np.array_equal(venv.venv._b.states[1:], moved[1:])  # the others keep running
    assert venv.env_method("reset", indices=[1]) and not np.array_equal(venv.venv._b.states[1], moved[1])
    with pytest.raises(IndexError):
        venv.get_attr("params", indices=[4])
    assert obs.shape == (4, venv.observation_space.shape[0])


def test_vec_video_recorder(tmp_path):
    pytest.importorskip("moviepy")
    from stable_baselines3.common.vec_env import VecVideoRecorder

    venv = SB3VecEnv("ServoPneumatic-v0", num_envs=2, render_mode="rgb_array")
    assert venv.metadata["render_fps"] == pytest.approx(1000.0)  # a frame per 1 ms step: real time
    rec = VecVideoRecorder(venv, str(tmp_path), record_video_trigger=lambda s: s == 0, video_length=5)
    rec.reset()
    for _ in range(6):
        rec.step(np.zeros((2, 2), np.float32))
    rec.close()
    assert list(tmp_path.glob("*.mp4"))


def _record_seconds(vec_env, folder, steps: int) -> float:
    """Length of the mp4 that VecVideoRecorder writes over ``steps`` steps (as rl_zoo3's record_video)."""
    from stable_baselines3.common.vec_env import VecVideoRecorder

    rec = VecVideoRecorder(vec_env, str(folder), record_video_trigger=lambda s: s == 0, video_length=steps)
    rec.reset()
    for _ in range(steps):
        rec.step(np.zeros((vec_env.num_envs, 2), np.float32))
    rec.close()
    return mp4_seconds(folder)


def test_vec_video_recorder_plays_in_real_time_over_both_vec_envs(tmp_path):
    """0.2 s simulated (200 steps of 1 ms) -> 0.2 s of video, over the native adapter and over
    DummyVecEnv of the single env (what rl_zoo3's record_video builds); both report one fps."""
    pytest.importorskip("moviepy")
    from stable_baselines3.common.env_util import make_vec_env

    steps, dt = 200, 1e-3
    native = SB3VecEnv("ServoPneumatic-v0", num_envs=2, render_mode="rgb_array")
    dummy = make_vec_env("ServoPneumatic-v0", n_envs=1, env_kwargs={"render_mode": "rgb_array"})
    single = gym.make("ServoPneumatic-v0", render_mode="rgb_array")
    assert native.metadata["render_fps"] == dummy.get_attr("metadata")[0]["render_fps"] == single.metadata["render_fps"]
    for name, venv in (("native", native), ("dummy", dummy)):
        (tmp_path / name).mkdir()
        assert _record_seconds(venv, tmp_path / name, steps) == pytest.approx(steps * dt, rel=0.05), name


def test_rl_zoo_record_video_env_plays_in_real_time(tmp_path, monkeypatch):
    """rl_zoo3.record_video: create_test_env(render_mode="rgb_array") under VecVideoRecorder."""
    pytest.importorskip("moviepy")
    import gymnasium

    # importing rl_zoo3 replaces gymnasium's TimeLimit for the whole process (rl_zoo3/gym_patches.py:
    # it adds info["TimeLimit.truncated"]); monkeypatch puts Gymnasium's own back after this test
    for owner in (gymnasium.wrappers, gymnasium.wrappers.common, gymnasium.envs.registration):
        monkeypatch.setattr(owner, "TimeLimit", getattr(owner, "TimeLimit", None), raising=False)
    utils = pytest.importorskip("rl_zoo3.utils")

    env = utils.create_test_env("ServoPneumatic-v0", n_envs=1, hyperparams={}, env_kwargs={"render_mode": "rgb_array"})
    assert _record_seconds(env, tmp_path, 200) == pytest.approx(0.2, rel=0.05)


def test_other_ids_are_refused_naming_the_supported_ones_and_the_module_form_works():
    with pytest.raises(ValueError, match=r"CartPole-v1.*ServoPneumatic-v0"):
        SB3VecEnv("CartPole-v1")
    with pytest.raises(ValueError, match="ServoPneumaticForce-v0"):
        SB3VecEnv("NoSuchEnv-v0")
    venv = SB3VecEnv("pneumatic_gym:ServoPneumaticForce-v0", num_envs=1)
    assert venv.spec_task.task == "force"


def test_get_attr_error_names_the_sub_envs_that_lack_the_attribute():
    venv = SB3VecEnv("ServoPneumatic-v0", num_envs=4)
    venv.set_attr("tag", "x", indices=[1, 2])
    with pytest.raises(AttributeError, match=r"not on \[0, 3\]$"):
        venv.get_attr("tag")
    with pytest.raises(AttributeError, match=r"not on \[3\]$"):
        venv.get_attr("tag", indices=[2, 3])
