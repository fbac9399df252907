"""DAgger from the oracle: the labels are the oracle's actions, the mixing is by blocks, the fit
learns a known correction, and a run folder loads like any residual policy."""

import gymnasium as gym
import numpy as np
import pytest

from pneumatic_gym.benchmark.rollout import kinds_in_turn, rollout
from pneumatic_gym.control.cascade import CascadeGains
from pneumatic_gym.control.oracle import OracleAgent, OracleSettings
from pneumatic_gym.rl import dagger
from pneumatic_gym.rl.residual import ResidualAgent, base_policy, combine

ENV = "ServoPneumatic-v0"
TINY = OracleSettings(samples=4, horizon_steps=5, knot_steps=5, update="best")


class _Const:
    def __init__(self, u):
        self.u = np.asarray(u, np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.broadcast_to(self.u, (len(np.atleast_2d(obs)), 2)).copy(), None


def test_residual_target_reaches_every_action_at_scale_2_and_the_nearest_below():
    rng = np.random.default_rng(0)
    a_b, a_o = rng.uniform(-1, 1, (1000, 2)), rng.uniform(-1, 1, (1000, 2))
    np.testing.assert_allclose(combine(a_b, dagger.residual_target(a_b, a_o, 2.0), 2.0), a_o, atol=1e-6)
    # at scale s the applied action moves at most s from the base: the shortfall is |a_o - a_b| - s
    got = combine(a_b, dagger.residual_target(a_b, a_o, 0.5), 0.5)
    np.testing.assert_allclose(np.abs(got - a_o), np.maximum(np.abs(a_o - a_b) - 0.5, 0.0), atol=1e-6)


def test_beta_schedule_is_ross_et_al():
    assert dagger.beta(0, 0.5) == 1.0
    assert dagger.beta(3, 0.5) == pytest.approx(0.125)
    assert dagger.beta(2, 0.0) == 0.0


def test_collection_seeds_avoid_validation_training_and_suite_seeds():
    from pneumatic_gym.benchmark.suite import SUITE_SEED
    from pneumatic_gym.rl.hpsearch import VALIDATION, validation_seeds

    seeds = {s for seed in (1, 2, 3) for it in range(4) for s in dagger.collection_seeds(seed, it, 40)}
    assert len(seeds) == 3 * 4 * 40  # no episode twice
    assert not seeds & set(validation_seeds(VALIDATION))
    assert min(seeds) > 64 + 10_000 + 3  # the training streams (seed + i) and their eval env (seed + 10000)
    assert max(seeds) < SUITE_SEED


def _setup(n, student=None, beta=1.0, block=50):
    episodes = kinds_in_turn(range(900, 900 + n), {"randomize": True})
    envs = [gym.make(ENV, **ep.env_kwargs) for ep in episodes]
    nominal = gym.make(ENV)
    base = base_policy(nominal, "cascade", CascadeGains().to_dict())
    oracle = OracleAgent(envs, TINY, seeds=range(n))
    return episodes, envs, dagger.Collector(envs, base, oracle, student, 2.0, beta, block, seed=0)


def test_oracle_driven_collection_records_the_applied_oracle_actions():
    episodes, envs, col = _setup(2)
    traces = rollout(col, ENV, episodes, 30, envs=envs)
    got = col.samples([len(t["x_m"]) for t in traces])
    assert got["obs"].shape == (60, 11)
    applied = np.concatenate([t["actions"] for t in traces])
    np.testing.assert_allclose(got["a_oracle"], applied, atol=1e-7)  # the labels are what the plant got
    assert not np.allclose(got["a_base"], got["a_oracle"])  # and the base is a different controller


def test_student_driven_collection_applies_base_plus_scaled_student():
    episodes, envs, col = _setup(2, student=_Const([0.25, -0.1]), beta=0.0)
    traces = rollout(col, ENV, episodes, 20, envs=envs)
    got = col.samples([len(t["x_m"]) for t in traces])
    np.testing.assert_allclose(got["applied"], combine(got["a_base"], np.array([[0.25, -0.1]]), 2.0), atol=1e-6)
    np.testing.assert_allclose(np.concatenate([t["actions"] for t in traces]), got["applied"], atol=1e-7)


def test_mixing_switches_driver_only_at_block_starts():
    episodes, envs, col = _setup(1, student=_Const([0.5, -0.5]), beta=0.5, block=5)
    rollout(col, ENV, episodes, 40, envs=envs)
    got = col.samples([40])
    oracle = got["driver"][:, 0]
    np.testing.assert_allclose(got["applied"][oracle], got["a_oracle"][oracle], atol=1e-7)
    student = combine(got["a_base"], np.array([[0.5, -0.5]]), 2.0)
    np.testing.assert_allclose(got["applied"][~oracle], student[~oracle], atol=1e-7)
    blocks = oracle.reshape(8, 5)
    assert np.all(blocks == blocks[:, :1])  # one driver a block
    assert 0 < blocks[:, 0].sum() < 8  # and both drove (seed 0)


def test_collector_without_student_must_let_the_oracle_drive():
    with pytest.raises(ValueError, match="beta"):
        _setup(1, student=None, beta=0.5)


def test_fit_learns_a_known_correction():
    rng = np.random.default_rng(1)
    obs = rng.normal(0.0, 1.0, (6000, 11)).astype(np.float32) * np.linspace(0.01, 100, 11)  # unnormalized scales
    a_b = rng.uniform(-0.8, 0.8, (6000, 2))
    u_true = 0.3 * np.tanh(np.stack([obs[:, 0] / 0.01, -obs[:, 10] / 100], axis=1))
    a_o = np.clip(a_b + 2.0 * u_true, -1, 1)
    policy, mean, var, held = dagger.fit(
        {"obs": obs, "a_base": a_b, "a_oracle": a_o}, 2.0, [64, 64], 800, 256, 3e-3, seed=0
    )
    np.testing.assert_allclose(mean, obs.mean(0), rtol=1e-6)
    assert held < 0.05  # applied-action RMSE on held-out labels, against a correction of std ~0.4
    zero, _, _, held0 = dagger.fit({"obs": obs, "a_base": a_b, "a_oracle": a_b}, 2.0, [64, 64], 300, 512, 3e-3, 0)
    assert held0 < 0.02  # an oracle that equals the base: the student learns no correction


def test_a_tiny_run_writes_a_residual_policy_folder_that_loads(tmp_path):
    from pneumatic_gym.rl.loading import load_run

    out = tmp_path / "dg"
    args = dagger.Args(out=str(out), **{**dagger.SMOKE, "iterations": 2, "n_steps": 40, "validation_episodes": 2})
    dagger.run(args)
    rows = (out / "dagger.csv").read_text().splitlines()
    assert rows[0].startswith("iteration,beta,samples") and len(rows) == 3
    assert [r.split(",")[:3] for r in rows[1:]] == [["0", "1.0", "80"], ["1", "0.5", "160"]]
    loaded = load_run(out)
    assert isinstance(loaded.agent, ResidualAgent) and loaded.agent.scale == 2.0
    env = gym.make(ENV)
    obs, _ = env.reset(seed=0)
    a, _ = loaded.agent.predict(obs[None], episode_start=np.array([True]))
    assert a.shape == (1, 2) and np.all(np.abs(a) <= 1)
    with pytest.raises(FileExistsError, match="exists"):
        dagger.run(args)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("scale", 3.0, "scale"),
        ("iterations", 0, "iterations"),
        ("beta_decay", 1.5, "beta_decay"),
        ("oracle", '{"samples": 1}', "samples"),
        ("episodes", 5000, "iterations x episodes"),
    ],
)
def test_bad_arguments_are_refused_by_name_before_the_folder_exists(tmp_path, field, value, match):
    out = tmp_path / "bad"
    with pytest.raises(ValueError, match=match):
        dagger.run(dagger.Args(out=str(out), **{field: value}))
    assert not out.exists()


def test_a_resumed_run_equals_the_uninterrupted_one(tmp_path):
    smoke = {**dagger.SMOKE, "n_steps": 40}
    whole, first, resumed = tmp_path / "whole", tmp_path / "first", tmp_path / "resumed"
    dagger.run(dagger.Args(out=str(whole), **{**smoke, "iterations": 3}))
    dagger.run(dagger.Args(out=str(first), **{**smoke, "iterations": 2}))
    dagger.run(dagger.Args(out=str(resumed), **{**smoke, "iterations": 3, "resume": str(first)}))
    for it in range(3):  # the source's labels copied, the new iteration collected by the source's student
        with np.load(whole / f"labels-{it}.npz") as a, np.load(resumed / f"labels-{it}.npz") as b:
            assert a.files == b.files
            for k in a.files:
                np.testing.assert_array_equal(a[k], b[k])
    cut = [0, 1, 2, 3, 6]  # iteration, beta, samples, faults, held-out RMSE (not the timings)
    rows = [
        [[r.split(",")[i] for i in cut] for r in (p / "dagger.csv").read_text().splitlines()] for p in (whole, resumed)
    ]
    assert rows[0] == rows[1] and len(rows[0]) == 4


@pytest.mark.parametrize(
    ("change", "match"),
    [({"iterations": 2}, "must exceed"), ({"scale": 1.0}, "scale"), ({"seed": 2}, "seed"), ({"workers": 2}, "workers")],
)
def test_resume_refuses_a_source_of_other_settings_by_name(tmp_path, change, match):
    src = tmp_path / "src"
    dagger.run(dagger.Args(out=str(src), **{**dagger.SMOKE, "iterations": 2}))
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=match):
        dagger.run(dagger.Args(out=str(out), **{**dagger.SMOKE, "iterations": 3, "resume": str(src), **change}))
    assert not out.exists()
