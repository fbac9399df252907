"""The run-time mix of a DAgger student: a copy runs the chosen mix, scale 0 inside an endless
gate is the base alone, the trained scale inside it is the trained policy."""

import gymnasium as gym
import numpy as np
import pytest

from pneumatic_gym.rl import dagger
from pneumatic_gym.rl.loading import load_run
from studies import dagger_mix


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("dm") / "dg"
    dagger.run(dagger.Args(out=str(out), **dagger.SMOKE))
    return out


def _actions(agent, n=25):
    env = gym.make("ServoPneumatic-v0")
    obs, _ = env.reset(seed=4, options={"reference": {"kind": "step"}})
    acts = []
    for k in range(n):
        a, _ = agent.predict(obs[None], episode_start=np.array([k == 0]))
        acts.append(a[0])
        obs, *_ = env.step(a[0])
    return np.array(acts)


def test_apply_writes_a_copy_that_runs_the_mix_without_the_labels(run, tmp_path):
    dst = dagger_mix.apply(dagger_mix.Args(run=str(run), apply="30,0.5", out=str(tmp_path / "mix")))
    agent = load_run(dst).agent
    assert agent.scale == 0.5 and agent.gate == (0.03, 2.0)
    assert (run / "labels-0.npz").exists() and not list(dst.glob("labels-*"))
    with pytest.raises(FileExistsError, match="exists"):
        dagger_mix.apply(dagger_mix.Args(run=str(run), apply="30,0.5", out=str(dst)))


def test_limiting_mixes_are_the_base_and_the_trained_policy(run, tmp_path):
    from pneumatic_gym.control.baselines import load_baseline

    trained = _actions(load_run(run).agent)
    same = dagger_mix.apply(dagger_mix.Args(run=str(run), apply="1e9,2", out=str(tmp_path / "same")))
    np.testing.assert_array_equal(_actions(load_run(same).agent), trained)  # the trained scale everywhere
    base_only = dagger_mix.apply(dagger_mix.Args(run=str(run), apply="1e9,0", out=str(tmp_path / "base")))
    cascade = load_baseline("cascade", "ServoPneumatic-v0").agent
    np.testing.assert_allclose(_actions(load_run(base_only).agent), _actions(cascade), atol=1e-6)


def test_force_gates_are_in_newtons(tmp_path):
    out = tmp_path / "dgf"
    dagger.run(dagger.Args(out=str(out), env_id="ServoPneumaticForce-v0", **dagger.SMOKE))
    dst = dagger_mix.apply(dagger_mix.Args(run=str(out), apply="0.5,0.3", out=str(tmp_path / "mixf")))
    agent = load_run(dst).agent
    assert agent.scale == 0.3 and agent.gate == (0.5, 2.0)  # 0.5 N, not 0.5 mm
