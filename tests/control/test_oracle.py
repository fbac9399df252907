"""The optimal-control oracle: its plan predicts the env exactly, and it controls.

The oracle plans with copies of the env's own arrays and integrator, so the cost its kernel
predicts for an action sequence must be the cost of the env actually stepped with those
actions (computed here from the env's infos, independently of the kernel). On a tiny budget,
run through the benchmark's own rollout and metrics, it must beat a controller that does
nothing and one that sits at full drive.
"""

import gymnasium as gym
import numpy as np
import pytest

import pneumatic_gym  # noqa: F401
from pneumatic_gym.benchmark.rollout import Episode, rollout
from pneumatic_gym.benchmark.scoring import gap_closed, score
from pneumatic_gym.benchmark.suite import Scenario
from pneumatic_gym.control import oracle_kernel as OK
from pneumatic_gym.control.oracle import OracleAgent, OracleSettings

ENV = "ServoPneumatic-v0"
TINY = OracleSettings(samples=8, horizon_steps=12, knot_steps=4)


class Constant:
    """A trivial controller: the same action every step."""

    def __init__(self, a):
        self.a = np.asarray(a, dtype=np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.tile(self.a, (len(np.atleast_2d(obs)), 1)), None


def _episode(kind="step"):
    return Episode({"randomize": False}, 3, {"reference": {"kind": kind}, "x0_m": 0.0})


@pytest.mark.parametrize(
    "kwargs",
    [{"randomize": False}, {"randomize": True}, {"randomize": True, "nominal_params": "rig", "ranges": "rig"}],
    ids=["nominal", "randomized", "rig"],
)
def test_the_plan_predicts_the_env_exactly(kwargs):
    """Cost of a random sequence from the kernel == the same cost from the env's infos, with a
    randomized plant (latency, pipe, noise drawn) too, and a rig plant (ISO 6358 valves, tube
    line, coil lag, hysteresis, spool offset, encoder, pressure lag): the prediction has no
    model error."""
    env = gym.make(ENV, **kwargs)
    env.reset(seed=5, options={"reference": {"kind": "sine"}})
    u = env.unwrapped
    for a in ([0.3, -0.3], [0.5, -0.2], [0.1, 0.4]):  # fill the latency ring with something
        env.step(np.array(a, dtype=np.float32))
    v = u.plant_view()
    rng = np.random.default_rng(0)
    seq = rng.uniform(-1.2, 1.2, (25, 2)).astype(np.float32).astype(np.float64)  # what the env receives
    e_scale, w_rate = 1e-3, 0.1
    w = np.array([e_scale, w_rate, 0.0, 1.0, 0.0, 0.0])
    plant = (v.state, v.hist, v.prm, v.ring)
    cfg = (v.head, v.latency_steps, v.max_current_a, v.sim_dt_s, v.n_substeps, v.force_task)
    base = (False, np.zeros((1, 30)), np.zeros(26), np.zeros(40), np.zeros(0, dtype=np.int64))
    predicted = OK.rollout_cost(seq, plant, v.diag, v.refs, v.ref_index, cfg, w, base)
    prev = v.ring[v.head].copy()
    cost = 0.0
    for a in seq:
        _, _, _, _, info = env.step(a.astype(np.float32))
        applied = np.clip(a, -1, 1)  # the env clips (documented)
        cost += ((info["ref"] - info["x_m"]) / e_scale) ** 2 + w_rate * float(np.sum((applied - prev) ** 2))
        prev = applied
    assert predicted == pytest.approx(cost, rel=1e-12)


def test_the_gap_cost_is_the_contact_springs_force_out_of_contact():
    """Force task, gap_cost: the kernel's cost == the one computed from the env's infos with the
    error taken against k_c (x - x_c) where the rod is off the wall (the episode's own k_c, x_c),
    against the true contact force on it; without gap_cost, against the contact force alone."""
    env = gym.make("ServoPneumaticForce-v0", randomize=True)
    env.reset(seed=4)
    u = env.unwrapped
    prm = u.params
    v = u.plant_view()
    seq = np.tile([0.6, -0.6], (40, 1)).astype(np.float64)  # drives the rod toward the wall
    plant = (v.state, v.hist, v.prm, v.ring)
    cfg = (v.head, v.latency_steps, v.max_current_a, v.sim_dt_s, v.n_substeps, v.force_task)
    base = (False, np.zeros((1, 30)), np.zeros(26), np.zeros(40), np.zeros(0, dtype=np.int64))
    costs = [
        OK.rollout_cost(seq, plant, v.diag, v.refs, v.ref_index, cfg, np.array([0.3, 0.0, 0.0, 1.0, 0.0, g]), base)
        for g in (0.0, 1.0)
    ]
    plain = gap = 0.0
    off_wall = 0
    for a in seq:
        _, _, _, _, info = env.step(a.astype(np.float32))
        f = info["force_n"]
        y = f if f > 0.0 else prm.contact_stiffness_n_per_m * (info["x_m"] - prm.contact_position_m)
        off_wall += f <= 0.0
        plain += ((info["ref"] - f) / 0.3) ** 2
        gap += ((info["ref"] - y) / 0.3) ** 2
    assert off_wall > 0  # the check covers the gap
    assert costs[0] == pytest.approx(plain, rel=1e-12)
    assert costs[1] == pytest.approx(gap, rel=1e-6)  # the gap from the infos' x_m, not the state's bits
    assert costs[1] > costs[0]


TAIL = OracleSettings(samples=8, horizon_steps=12, knot_steps=4, tail_steps=20, update="best", bang_steps=(5,))
REPLAN = OracleSettings(samples=8, horizon_steps=12, knot_steps=4, tail_steps=20, update="best", replan_steps=3)


@pytest.mark.parametrize("settings", [TINY, TAIL, REPLAN], ids=["mppi", "tail-best-bang", "replan-3"])
def test_the_oracle_beats_trivial_controllers_through_the_benchmark_rollout(settings):
    eps = [_episode("sine"), _episode("chirp")]  # references that move from the start
    scen = [Scenario(f"{e.options['reference']['kind']}-0/nominal", "x", "nominal", e) for e in eps]
    n = 150
    envs = [gym.make(ENV, **e.env_kwargs) for e in eps]
    got = score(rollout(OracleAgent(envs, settings), ENV, eps, n, envs=envs), scen, "position", 1e-3)
    for trivial in (Constant([0.0, 0.0]), Constant([1.0, -1.0])):
        ref = score(rollout(trivial, ENV, eps, n), scen, "position", 1e-3)
        for g, r in zip(got, ref):
            assert not g["fault"]
            assert g["rmse"] < r["rmse"]
            assert g["itae"] < r["itae"]


def test_replanning_every_k_steps_plans_once_per_k_and_restarts_with_the_episode():
    """replan_steps = 3 over 10 control steps: plans at steps 0, 3, 6, 9 (4 = ceil(10 / 3)); a
    new episode plans at its first step again."""
    env = gym.make(ENV, randomize=False)
    env.reset(seed=0)
    agent = OracleAgent([env], OracleSettings(samples=4, horizon_steps=6, knot_steps=3, replan_steps=3))
    obs = np.zeros((1, 1))
    for _ in range(10):
        a, _ = agent.predict(obs)
        env.step(a[0])
    planner = agent.planners[0]
    assert planner.plans == 4
    env.reset(seed=1)
    agent.predict(obs, episode_start=np.array([True]))
    assert planner.plans == 5


def test_the_rig_base_plans_on_the_rig_tuned_cascade():
    """base = "cascade_rig": the shadow cascade's gains are the rig-tuned ones, not the v1 ones."""
    from pneumatic_gym.control.baselines import BASELINES

    env = gym.make(ENV, randomize=False)
    rig = OracleAgent([env], OracleSettings(samples=4, horizon_steps=6, base="cascade_rig"), env_id=ENV)
    v1 = OracleAgent([env], OracleSettings(samples=4, horizon_steps=6), env_id=ENV)
    np.testing.assert_array_equal(rig.planners[0].g, BASELINES["cascade_rig"].gains(ENV).vector())
    np.testing.assert_array_equal(v1.planners[0].g, BASELINES["cascade"].gains(ENV).vector())
    assert not np.array_equal(rig.planners[0].g, v1.planners[0].g)


def test_the_oracle_result_does_not_depend_on_its_neighbours():
    """Each env has its own planner and seed: an episode run alone or beside another is the same."""
    e1, e2 = _episode("step"), _episode("chirp")
    n = 40
    envs = [gym.make(ENV, **e.env_kwargs) for e in (e1, e2)]
    both = rollout(OracleAgent(envs, TINY, seeds=[7, 8]), ENV, [e1, e2], n, envs=envs)
    env = [gym.make(ENV, **e1.env_kwargs)]
    alone = rollout(OracleAgent(env, TINY, seeds=[7]), ENV, [e1], n, envs=env)
    np.testing.assert_array_equal(both[0]["x_m"], alone[0]["x_m"])


@pytest.mark.parametrize(
    "bad",
    [
        {"samples": 1},
        {"horizon_steps": 0},
        {"noise_std": -1.0},
        {"base": "pid"},
        {"w_rate": float("nan")},
        {"update": "mean"},
        {"tail_steps": -1},
        {"bang_steps": (0,)},
        {"replan_steps": 0},
    ],
)
def test_bad_settings_name_the_field(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        OracleSettings(**bad)


def test_a_tail_needs_the_cascade_base():
    with pytest.raises(ValueError, match="tail_steps needs a cascade base"):
        OracleSettings(tail_steps=10, base="none")


def test_gap_closed_hand_computed():
    assert gap_closed(7.0, 7.0, 5.0) == 0.0  # the baseline itself
    assert gap_closed(5.0, 7.0, 5.0) == 1.0  # the oracle
    assert gap_closed(6.0, 7.0, 5.0) == 0.5
    assert gap_closed(8.0, 7.0, 5.0) == -0.5  # worse than the baseline
    assert np.isnan(gap_closed(6.0, 5.0, 5.0))  # no gap to close
