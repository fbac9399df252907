"""Constants have one source: the copies that remain are derived from it, and stay so."""

import inspect
import re
from dataclasses import fields

import numpy as np

from bench.soak import SCALED
from pneumatic_gym import ActuatorParams
from pneumatic_gym.benchmark import metrics as M
from pneumatic_gym.benchmark.scoring import TABLE_COLS
from pneumatic_gym.benchmark.suite import _HARD_LOW
from pneumatic_gym.envs import ENV_IDS, env_id_of, task_of
from pneumatic_gym.envs import randomization as R


def test_env_registry_round_trips():
    for env_id, task in ENV_IDS.items():
        assert task_of(env_id) == task and env_id_of(task) == env_id


def test_every_parameter_range_is_drawn():
    """A range of RandomizationRanges that names an ActuatorParams field is drawn by randomize_params
    (or, for the compliant stop's stiffness, by stop_draws, an episode's last draw)."""
    param_fields = set(ActuatorParams.field_names())
    ranged = {f.name for f in fields(R.RandomizationRanges)} & param_fields
    assert set(R.RANDOMIZED_FIELDS) | set(R.RIG_FIELDS) | set(R.STOP_SCALE) == ranged  # rig, stops: only when a < b
    assert not set(R.RANDOMIZED_FIELDS) & set(R.RIG_FIELDS)
    assert len(R.RANDOMIZED_FIELDS) == len(set(R.RANDOMIZED_FIELDS))


def test_soak_and_suite_lists_come_from_the_randomization():
    assert SCALED == R.SCALE  # --widen stretches every scale range
    ranges = R.RandomizationRanges()
    for name in SCALED:  # a multiplicative range must bracket the nominal (factor 1)
        lo, hi = getattr(ranges, name)
        assert lo <= 1.0 <= hi, name
    src = inspect.getsource(R.RandomizationRanges)  # the fields declared as scale draws, *U(a,b)
    declared = set(re.findall(r"^\s+(\w+): tuple = .*# \*U\(a,b\)", src, re.M))
    # --widen leaves the rig and stop ranges (off by default) alone
    assert declared == set(SCALED) | set(R.RIG_SCALE) | set(R.STOP_SCALE)
    assert set(_HARD_LOW) <= set(R.RANDOMIZED_FIELDS)


def test_benchmark_columns_are_the_metrics():
    m = M.episode_metrics(np.zeros(50), np.r_[np.zeros(10), np.ones(40)], np.zeros((50, 2)), 0.0, 1e-3)
    assert TABLE_COLS is M.LOWER_IS_BETTER and set(TABLE_COLS) == set(m)
