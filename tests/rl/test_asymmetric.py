"""Asymmetric actor-critic: the critic reads the privileged entries, the actor never does."""

import json

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import yaml
from stable_baselines3 import PPO

from pneumatic_gym.commands import evaluate
from pneumatic_gym.rl import train
from pneumatic_gym.rl.asymmetric import AsymmetricActorCriticPolicy, MaskedFlatten, n_privileged
from pneumatic_gym.rl.config import ConfigError, validate
from pneumatic_gym.rl.loading import NormalizedModel


def _model(n_priv: int = 3, obs_dim: int = 8):
    from stable_baselines3.common.env_util import make_vec_env

    class Box(gym.Env):
        observation_space = gym.spaces.Box(-1.0, 1.0, (obs_dim,), np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

        def reset(self, seed=None, options=None):
            return np.zeros(obs_dim, np.float32), {}

        def step(self, a):
            return np.zeros(obs_dim, np.float32), 0.0, False, False, {}

    return PPO(
        AsymmetricActorCriticPolicy,
        make_vec_env(Box, 1),
        n_steps=8,
        batch_size=8,
        policy_kwargs={"n_privileged": n_priv, "net_arch": [8]},
        device="cpu",
    )


def test_the_actor_ignores_the_privileged_entries_and_the_critic_reads_them(tmp_path):
    model = _model(3, 8)
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1, 1, (5, 8)).astype(np.float32)
    other = obs.copy()
    other[:, -3:] = rng.uniform(-1, 1, (5, 3))  # only the privileged entries differ
    a1, _ = model.predict(obs, deterministic=True)
    a2, _ = model.predict(other, deterministic=True)
    np.testing.assert_array_equal(a1, a2)
    with th.no_grad():
        v1, v2 = (model.policy.predict_values(th.as_tensor(o)) for o in (obs, other))
    assert not th.allclose(v1, v2)
    # the mask and the class survive save and load
    model.save(tmp_path / "m.zip")
    back = PPO.load(tmp_path / "m.zip", device="cpu")
    assert isinstance(back.policy, AsymmetricActorCriticPolicy) and back.policy.n_privileged == 3
    np.testing.assert_array_equal(back.predict(other, deterministic=True)[0], a1)
    # on an env without the privileged entries the zeros padded in give the same actions
    pad = NormalizedModel(back)
    np.testing.assert_array_equal(pad.predict(obs[:, :5])[0], a1)
    np.testing.assert_array_equal(pad.predict(obs)[0], a1)  # full observations pass as they are


def test_bad_mask_and_configs_are_refused_with_the_field_named():
    with pytest.raises(ValueError, match="n_privileged = 0"):
        MaskedFlatten(gym.spaces.Box(-1, 1, (4,)), 0)
    with pytest.raises(ValueError, match="include_privileged"):
        n_privileged("ServoPneumatic-v0", {"randomize": True})
    ok = {"n_envs": 2, "total_timesteps": 64, "policy": "AsymmetricMlpPolicy"}
    validate({**ok, "env_kwargs": {"include_privileged": True}}, "ppo")
    with pytest.raises(ConfigError, match="include_privileged"):
        validate({**ok, "env_kwargs": {}}, "ppo")
    with pytest.raises(ConfigError, match="algo ppo"):
        validate({**ok, "env_kwargs": {"include_privileged": True}}, "sac")


def test_the_env_appends_as_many_privileged_entries_as_it_names():
    kw = {"randomize": True, "include_privileged": True}
    n = n_privileged("ServoPneumatic-v0", kw)
    plain = gym.make("ServoPneumatic-v0", randomize=True).observation_space.shape[0]
    assert n > 0 and gym.make("ServoPneumatic-v0", **kw).observation_space.shape[0] == plain + n


@pytest.mark.slow
def test_an_asymmetric_residual_run_trains_and_benchmarks_without_privileged_entries(tmp_path):
    from pneumatic_gym.control.cascade import CascadeGains

    cfg = tmp_path / "configs"
    cfg.mkdir()
    section = {
        "n_envs": 2,
        "total_timesteps": 128,
        "policy": "AsymmetricMlpPolicy",
        "normalize": {"norm_obs": True},
        "env_kwargs": {"randomize": True, "include_privileged": True},
        "residual": {"base": "cascade", "scale": 0.15, "gains": CascadeGains().to_dict()},
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "policy_kwargs": {"net_arch": [8]},
    }
    (cfg / "ppo.yml").write_text(yaml.safe_dump({"ServoPneumatic-v0": section}))
    runs = tmp_path / "runs"
    flags = ["--eval-freq", "0", "--checkpoint-freq", "0", "--no-progress-bar"]
    train.main(["--algo", "ppo", "--config-dir", str(cfg), "--runs-dir", str(runs), "--name", "asym", *flags])
    out = tmp_path / "bench"
    short = ["--n-per-kind", "1", "--n-random-plants", "0", "--n-steps", "40", "--no-figures"]
    evaluate.main([str(runs / "asym"), "--out", str(out), "--no-progress-bar", *short])
    label = json.loads((out / "summary.json").read_text())["agents"]["asym"]["label"]
    assert "asymmetric critic" in label and "residual on cascade" in label
