"""Hyperparameters SB3 takes unchecked are refused with their valid range (issue: --set gamma=2,
clip_range=-1 trained without complaint); every shipped config passes."""

from pathlib import Path

import pytest
import yaml

from pneumatic_gym.rl.config import CONFIG_DIR, SMOKE_HYPERPARAMS, ConfigError, validate


@pytest.mark.parametrize(
    "key, value, needle",
    [
        ("gamma", 2, "gamma = 2; must be a number in (0, 1]"),  # a discount above 1 diverges
        ("gamma", 0, "gamma = 0; must be a number in (0, 1]"),
        ("gamma", "x", "gamma = 'x'"),
        ("gamma", True, "gamma = True"),
        ("clip_range", -1, "clip_range = -1; must be a number in (0, inf)"),
        ("gae_lambda", 1.5, "gae_lambda = 1.5; must be a number in [0, 1]"),
        ("ent_coef", -0.1, "ent_coef = -0.1; must be a number in [0, inf)"),
        ("n_epochs", 0, "n_epochs = 0; must be an integer in [1, inf)"),
        ("n_steps", 1.5, "n_steps = 1.5; must be an integer in [1, inf)"),
        ("max_grad_norm", float("nan"), "max_grad_norm = nan"),
    ],
)
def test_out_of_range_values_name_the_key_and_range(key, value, needle):
    with pytest.raises(ConfigError) as exc:
        validate({**SMOKE_HYPERPARAMS["ppo"], key: value}, "ppo", where="--set")
    assert needle in str(exc.value) and str(exc.value).startswith("--set:")


@pytest.mark.parametrize("arch", ["foo", [64, 0], [64.5], {"pi": [8], "x": [8]}, {}])
def test_a_bad_net_arch_is_refused(arch):
    with pytest.raises(ConfigError, match="policy_kwargs.net_arch"):
        validate({**SMOKE_HYPERPARAMS["ppo"], "policy_kwargs": {"net_arch": arch}}, "ppo")
    validate({**SMOKE_HYPERPARAMS["ppo"], "policy_kwargs": {"net_arch": {"pi": [8], "vf": [16, 16]}}}, "ppo")


def test_sac_keeps_its_automatic_entropy_coefficient():
    validate({**SMOKE_HYPERPARAMS["sac"], "ent_coef": "auto", "tau": 0.005}, "sac")
    with pytest.raises(ConfigError, match="tau = 2"):
        validate({**SMOKE_HYPERPARAMS["sac"], "tau": 2}, "sac")


@pytest.mark.parametrize("path", sorted(p for p in CONFIG_DIR.rglob("*.yml") if p.parent.name not in ("search", "zoo")))
def test_shipped_configs_pass(path: Path):
    for env_id, hp in yaml.safe_load(path.read_text()).items():
        validate(hp, path.stem, where=f"{path.name}[{env_id}]")
