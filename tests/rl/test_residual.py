"""Residual RL: the applied action is base + scale x residual, in training and in evaluation."""

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml

from pneumatic_gym.commands import evaluate
from pneumatic_gym.control.cascade import CascadeGains
from pneumatic_gym.rl import train
from pneumatic_gym.rl.config import ConfigError, validate
from pneumatic_gym.rl.residual import ResidualAgent, base_policy, combine, gate_of, hold_of, residual_vec_env, scales
from pneumatic_gym.rl.training import make_vec_env


def test_combine_adds_scaled_residual_and_clips():
    out = combine(np.array([[0.5, -0.9]]), np.array([[1.0, -1.0]]), 0.3)
    np.testing.assert_allclose(out, [[0.8, -1.0]], rtol=1e-6)
    assert out.dtype == np.float32


class _Const:
    def __init__(self, a):
        self.a = np.asarray(a, np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.broadcast_to(self.a, (len(np.atleast_2d(obs)), 2)).copy(), None


def test_zero_residual_is_the_baseline_and_the_vec_env_applies_the_sum():
    env = gym.make("ServoPneumatic-v0")
    gains = CascadeGains().to_dict()
    obs, _ = env.reset(seed=3)
    base = base_policy(env, "cascade", gains)
    want, _ = base.predict(obs[None], episode_start=np.array([True]))
    agent = ResidualAgent(base_policy(env, "cascade", gains), _Const([0.0, 0.0]), 0.3)
    got, _ = agent.predict(obs[None], episode_start=np.array([True]))
    np.testing.assert_array_equal(got, want)
    # training side: the env receives base + 0.3 * residual: a twin env stepped with that sum
    # by hand (same seeds, so the same episodes) gives the same next observation
    venv = residual_vec_env(make_vec_env("ServoPneumatic-v0", 2, 5), "cascade", gains, 0.3)
    twin = make_vec_env("ServoPneumatic-v0", 2, 5)
    o, o_twin = venv.reset(), twin.reset()
    np.testing.assert_array_equal(o, o_twin)
    res = np.array([[0.5, -0.5], [-1.0, 1.0]], np.float32)
    a_base, _ = base_policy(twin, "cascade", gains).predict(o_twin, episode_start=np.ones(2, bool))
    o1, _, _, _ = venv.step(res)
    o1_twin, _, _, _ = twin.step(combine(a_base, res, 0.3))
    np.testing.assert_array_equal(o1, o1_twin)
    plain = make_vec_env("ServoPneumatic-v0", 2, 5)
    plain.reset()
    assert not np.array_equal(o1, plain.step(a_base)[0])  # and the residual did change something


class _Base:
    """A baseline that reads the observation's error entry (column 0, in units of 0.01 m)."""

    layout = {"error": slice(0, 1)}
    scale = {"error": 0.01}

    def predict(self, obs, state=None, episode_start=None):
        return np.full((len(obs), 2), 0.9, np.float32), None


def test_gate_gives_the_policy_gate_scale_only_beyond_the_error_threshold():
    obs = np.array([[0.5], [-2.5], [1.49], [-1.51]])  # errors 5, -25, 14.9, -15.1 mm
    got = scales(_Base(), obs, 0.15, (0.015, 1.0))
    np.testing.assert_allclose(got[:, 0], [0.15, 1.0, 0.15, 1.0])
    assert scales(_Base(), obs, 0.15, None) == 0.15  # no gate: the plain scale
    agent = ResidualAgent(_Base(), _Const([-1.0, 0.05]), 0.15, (0.015, 1.0))
    a, _ = agent.predict(obs)
    # inside the gate 0.9 + 0.15 r; beyond it 0.9 + r, clipped to the action box
    np.testing.assert_allclose(a, [[0.75, 0.9075], [-0.1, 0.95], [0.75, 0.9075], [-0.1, 0.95]], rtol=1e-6)
    with pytest.raises(ValueError, match="error"):
        scales(object(), obs, 0.15, (0.015, 1.0))


def test_gate_config_is_checked_and_read():
    assert gate_of({"base": "cascade"}) is None
    assert gate_of({"base": "cascade", "gate": 0.02}) == (0.02, 1.0)
    ok = {"n_envs": 2, "total_timesteps": 64, "policy": "MlpPolicy"}
    hp = {**ok, "residual": {"base": "cascade", "scale": 0.15, "gate": 0.015, "gate_scale": 1.0}}
    validate(hp, "ppo")
    for bad, word in (
        ({"gate": 0.0}, "residual.gate "),
        ({"gate": 0.01, "gate_scale": 3.0}, "gate_scale"),
        ({"gate_scale": 1.0}, "needs residual.gate"),
    ):
        with pytest.raises(ConfigError, match=word):
            validate({**ok, "residual": {"base": "cascade", "scale": 0.15, **bad}}, "ppo")


class _Count:
    """A policy whose residual is the number of calls so far (both channels, times 0.1)."""

    def __init__(self):
        self.calls = 0

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.calls += 1
        return np.full((len(np.atleast_2d(obs)), 2), 0.1 * self.calls, np.float32), None


def test_held_residual_is_refreshed_every_hold_steps_from_each_episode_start():
    agent = ResidualAgent(_Base(), _Count(), 0.1, None, hold=3)
    obs = np.zeros((2, 1))
    got = []
    for t in range(7):
        start = np.array([t == 0, t in (0, 4)])  # env 1 restarts at step 4
        got.append((agent.predict(obs, episode_start=start)[0][:, 0] - 0.9) / 0.1)
    # env 0 takes the policy's output at steps 0, 3, 6; env 1 at 0, 3 and again at 4 (restart)
    np.testing.assert_allclose(np.array(got)[:, 0], [0.1, 0.1, 0.1, 0.4, 0.4, 0.4, 0.7], atol=1e-5)
    np.testing.assert_allclose(np.array(got)[:, 1], [0.1, 0.1, 0.1, 0.4, 0.5, 0.5, 0.5], atol=1e-5)
    assert hold_of({"base": "cascade"}) == 1 and hold_of({"hold_steps": 5}) == 5


def test_held_residual_vec_env_steps_hold_times_and_sums_the_rewards():
    gains = CascadeGains().to_dict()
    venv = residual_vec_env(make_vec_env("ServoPneumatic-v0", 2, 5), "cascade", gains, 0.3, hold=3)
    twin = make_vec_env("ServoPneumatic-v0", 2, 5)
    venv.reset()
    o_twin = twin.reset()
    base = base_policy(twin, "cascade", gains)
    res = np.array([[0.5, -0.5], [-1.0, 1.0]], np.float32)
    o3, r3, d3, _ = venv.step(res)
    total, start = np.zeros(2), np.ones(2, bool)
    for _ in range(3):  # the baseline acts on every step, the residual is held
        a_base, _ = base.predict(o_twin, episode_start=start)
        start[:] = False
        o_twin, r, _, _ = twin.step(combine(a_base, res, 0.3))
        total += r
    np.testing.assert_array_equal(o3, o_twin)
    np.testing.assert_allclose(r3, total, rtol=1e-6)
    assert not d3.any()
    ok = {"n_envs": 2, "total_timesteps": 64, "policy": "MlpPolicy"}
    for bad in (0, 1.5, True):
        with pytest.raises(ConfigError, match="residual.hold_steps"):
            validate({**ok, "residual": {"base": "cascade", "scale": 0.15, "hold_steps": bad}}, "ppo")


@pytest.mark.slow
def test_residual_run_trains_and_benchmarks(tmp_path):
    cfg = tmp_path / "configs"
    cfg.mkdir()
    (cfg / "ppo.yml").write_text(
        yaml.safe_dump(
            {
                "ServoPneumatic-v0": {
                    "n_envs": 2,
                    "total_timesteps": 128,
                    "policy": "MlpPolicy",
                    "normalize": {"norm_obs": True},
                    "env_kwargs": {"randomize": True, "tracking_kernel_weight": 0.5},
                    "residual": {"base": "cascade", "scale": 0.3, "gains": CascadeGains().to_dict()},
                    "n_steps": 64,
                    "batch_size": 64,
                    "n_epochs": 1,
                    "policy_kwargs": {"net_arch": [8]},
                }
            }
        )
    )
    runs = tmp_path / "runs"
    train.main(
        [
            "--algo",
            "ppo",
            "--config-dir",
            str(cfg),
            "--runs-dir",
            str(runs),
            "--name",
            "res",
            "--eval-freq",
            "0",
            "--checkpoint-freq",
            "0",
            "--no-progress-bar",
        ]
    )
    saved = yaml.safe_load((runs / "res" / "config.yaml").read_text())
    assert saved["hyperparams"]["residual"]["gains"] == CascadeGains().to_dict()
    out = tmp_path / "bench"
    evaluate.main(
        [
            str(runs / "res"),
            "--out",
            str(out),
            "--n-per-kind",
            "1",
            "--n-random-plants",
            "0",
            "--n-steps",
            "60",
            "--no-progress-bar",
            "--no-figures",
        ]
    )
    summary = json.loads((out / "summary.json").read_text())
    assert "residual on cascade" in summary["agents"]["res"]["label"]


def test_base_fingerprint_follows_the_baselines_behaviour_and_evaluate_warns(tmp_path):
    import shutil

    from pneumatic_gym.rl.loading import load_run, shipped_policies
    from pneumatic_gym.rl.residual import base_fingerprint

    g = CascadeGains().to_dict()
    fp = base_fingerprint("ServoPneumatic-v0", "cascade", g, n_steps=50)
    assert fp == base_fingerprint("ServoPneumatic-v0", "cascade", g, n_steps=50)
    assert fp != base_fingerprint("ServoPneumatic-v0", "cascade", {**g, "omega_rad_s": 41.0}, n_steps=50)
    # a shipped residual policy whose recorded base behaviour differs is reported as stale
    src = next(p for p in shipped_policies() if p.name == "ppo_residual_position")
    run = tmp_path / src.name
    shutil.copytree(src, run)
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    cfg["hyperparams"]["residual"]["base_fingerprint"] = "0" * 16
    (run / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    notes = evaluate.stale_notes("ServoPneumatic-v0", None, [], [load_run(run)])
    assert any("acts differently" in n for n in notes)
