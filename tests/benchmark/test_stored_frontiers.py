"""The oracle frontiers stored with the package fit the suites they claim, so evaluate.py shows
them: same env, suite version, scenario names in order and episode length, made on the current
simulator, with a row per scenario that is a finished, fault-free run."""

import math

import pytest

from pneumatic_gym.benchmark.frontier import FRONTIER_DIR, load_frontier
from pneumatic_gym.commands.frontier import SUITES, suite_scenarios
from pneumatic_gym.envs import ENV_IDS, MAX_EPISODE_STEPS
from pneumatic_gym.provenance import simulator_fingerprint

STORED = sorted(
    (env_id, suite) for env_id in ENV_IDS for suite in SUITES if (FRONTIER_DIR / f"{env_id}-{suite}.json").exists()
)


def test_both_tasks_have_a_frontier_on_suite_v1_and_the_rig_suite():
    for env_id in ENV_IDS:
        assert (env_id, "v1") in STORED and (env_id, "rig") in STORED


@pytest.mark.parametrize(("env_id", "suite"), STORED, ids=[f"{e}-{s}" for e, s in STORED])
def test_a_stored_frontier_fits_its_suite(env_id, suite):
    scenarios, version = suite_scenarios(env_id, suite)
    rec, why = load_frontier(env_id, [s.name for s in scenarios], MAX_EPISODE_STEPS, suite, suite_version=version)
    assert why is None, why
    assert rec["env_id"] == env_id and rec["suite"] == suite
    assert rec["simulator_fingerprint"] == simulator_fingerprint()
    assert rec["command"].startswith("pneumatic-gym frontier")
    for row, sc in zip(rec["rows"], scenarios):
        assert row["plant"] == sc.plant and row["kind"] == sc.kind
        assert not row["fault"] and row["steps"] == MAX_EPISODE_STEPS
        assert math.isfinite(row["rmse"]) and math.isfinite(row["itae"])
