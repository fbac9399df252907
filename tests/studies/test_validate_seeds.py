"""The seed-selection study scores runs on their own training distribution: a residual run with
no authority (scale 1e-9, the config's range is (0, 2]) scores as its baseline alone; runs of different distributions are
refused. train.py records preset names of env_kwargs as the preset's values."""

import gymnasium as gym
import numpy as np
import pytest
import yaml

import pneumatic_gym  # noqa: F401  (registers the ids)
from pneumatic_gym.rl import train
from pneumatic_gym.rl.config import SMOKE_HYPERPARAMS, SMOKE_TRAIN_ARGS
from studies import validate_seeds

RIG = {"randomize": True, "nominal_params": "rig", "ranges": "rig"}


def _run(tmp_path, name, env_kwargs, residual):
    d = tmp_path / f"cfg_{name}"
    d.mkdir()
    hp = {**SMOKE_HYPERPARAMS["ppo"], "env_kwargs": env_kwargs, "residual": residual}
    (d / "ppo.yml").write_text(yaml.safe_dump({"ServoPneumatic-v0": hp}))
    runs = tmp_path / "runs"
    train.main(["--algo", "ppo", "--config-dir", str(d), "--runs-dir", str(runs), "--name", name, *SMOKE_TRAIN_ARGS])
    return runs / name


def test_no_authority_residual_scores_as_its_baseline_and_mixed_runs_are_refused(tmp_path):
    run = _run(tmp_path, "rig0", RIG, {"base": "cascade_rig", "scale": 1e-9})
    recorded = yaml.safe_load((run / "config.yaml").read_text())["hyperparams"]["env_kwargs"]
    assert isinstance(recorded["nominal_params"], dict) and isinstance(recorded["ranges"], dict)
    # the recorded values build the same plants as the names
    a, b = gym.make("ServoPneumatic-v0", **RIG), gym.make("ServoPneumatic-v0", **recorded)
    oa, _ = a.reset(seed=3)
    ob, _ = b.reset(seed=3)
    for _ in range(50):
        oa, *_ = a.step(np.array([0.4, -0.3], np.float32))
        ob, *_ = b.step(np.array([0.4, -0.3], np.float32))
    assert np.array_equal(oa, ob)

    args = validate_seeds.Args(runs=(str(run),), baselines="cascade_rig", n_steps=60)
    out = validate_seeds.validate(args)
    assert out[str(run)]["itae"] == pytest.approx(out["cascade_rig"]["itae"], rel=1e-6)
    assert out[str(run)]["rmse"] == pytest.approx(out["cascade_rig"]["rmse"], rel=1e-6)
    assert out["cascade_rig"]["itae"] > 0

    other = _run(tmp_path, "v1", {"randomize": True}, {"base": "cascade", "scale": 1e-9})
    with pytest.raises(ValueError, match="one training distribution"):
        validate_seeds.validate(validate_seeds.Args(runs=(str(run), str(other)), n_steps=10))
