"""The rig v2 distribution: the ``rig2`` preset is the rig preset with a bumper whose numbers are
those of its sources; ``RandomizationRanges.rig2()`` draws the bumper's stiffness and damping
ratio as the episode's last draw, so nothing else of an episode changes."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

from pneumatic_gym import ActuatorParams
from pneumatic_gym.envs import randomization as R
from pneumatic_gym.physics.friction import PassivityWarning

RIG, RIG2 = ActuatorParams.rig(), ActuatorParams.rig2()


def test_rig2_preset_is_the_rig_with_a_polyurethane_bumper():
    diff = {k for k, v in RIG2.to_dict().items() if RIG.to_dict()[k] != v}
    assert diff == {"stop_stiffness_n_per_m", "stop_damping_n_s_per_m"}
    # k = E A / t of a 1.5 mm pad of 4e-5 m2 at E = 20 MPa (the preset's note)
    assert RIG2.stop_stiffness_n_per_m == pytest.approx(20e6 * 4e-5 / 1.5e-3, rel=0.07)
    m = RIG2.piston_mass_kg + RIG2.load_mass_kg
    zeta = RIG2.stop_damping_n_s_per_m / (2 * math.sqrt(RIG2.stop_stiffness_n_per_m * m))
    assert 0.07 <= zeta <= 0.22  # elastomers' rebound resilience 30-65 % (ISO 4662)
    assert math.pi * math.sqrt(m / RIG2.stop_stiffness_n_per_m) == pytest.approx(1.05e-3, rel=0.01)
    assert set(ActuatorParams.provenance("rig2")) == set(ActuatorParams.field_names())
    assert ActuatorParams.provenance("rig2")["stop_stiffness_n_per_m"]["source"] == "assumed"


def _reset(nominal: str, ranges: str, seed: int, env_id: str = "ServoPneumatic-v0"):
    env = gym.make(env_id, nominal_params=nominal, ranges=ranges)
    obs, info = env.reset(seed=seed)
    out = (obs, info["sensor"], env.unwrapped.params)
    env.close()
    return out


@pytest.mark.parametrize("env_id", ["ServoPneumatic-v0", "ServoPneumaticForce-v0"])
def test_the_bumper_is_the_last_draw(env_id):
    """On the rig2 preset, the rig2 profile draws what the rig profile draws (plant, sensors,
    start, first observation), plus a bumper: the stops are the episode's last draw."""
    for seed in range(4):
        o1, s1, p1 = _reset("rig2", "rig", seed, env_id)
        o2, s2, p2 = _reset("rig2", "rig2", seed, env_id)
        assert np.array_equal(o1, o2) and s1 == s2
        stops = ("stop_stiffness_n_per_m", "stop_damping_n_s_per_m")
        assert {k: v for k, v in p1.to_dict().items() if k not in stops} == {
            k: v for k, v in p2.to_dict().items() if k not in stops
        }
        assert (p1.stop_stiffness_n_per_m, p1.stop_damping_n_s_per_m) == (5e5, 60.0)  # the preset's, undrawn
        assert p2.stop_stiffness_n_per_m != 5e5


def test_rigid_nominal_takes_no_stop_draw():
    """A rigid stop has no stiffness to scale: the rig2 ranges draw nothing on the rig v1 preset."""
    for seed in range(3):
        o1, s1, p1 = _reset("rig", "rig", seed)
        o2, s2, p2 = _reset("rig", "rig2", seed)
        assert np.array_equal(o1, o2) and s1 == s2 and p1 == p2 and p2.stop_stiffness_n_per_m == 0.0


def test_rig2_draws_follow_the_drawn_mass():
    """k_hs = 5e5 x U(0.4, 4); c_hs = 2 zeta sqrt(k_hs M) with zeta in [0.07, 0.22] of the episode's mass."""
    env = gym.make("ServoPneumatic-v0", nominal_params="rig2", ranges="rig2")
    zetas, ks = [], []
    for seed in range(200):
        env.reset(seed=seed)
        p = env.unwrapped.params
        m = p.piston_mass_kg + p.load_mass_kg
        ks.append(p.stop_stiffness_n_per_m)
        zetas.append(p.stop_damping_n_s_per_m / (2 * math.sqrt(p.stop_stiffness_n_per_m * m)))
    env.close()
    assert 2e5 * (1 - 1e-12) <= min(ks) and max(ks) <= 2e6 * (1 + 1e-12)
    assert 0.07 - 1e-12 <= min(zetas) and max(zetas) <= 0.22 + 1e-12
    assert max(ks) > 1.5e6 and min(ks) < 4e5 and max(zetas) > 0.2 and min(zetas) < 0.09  # the box is covered


def test_stop_draws_alone():
    """stop_draws: nothing without stop ranges or on a rigid stop; else the closed forms above."""
    rng = np.random.default_rng(0)
    assert R.stop_draws(RIG2, rng, R.RandomizationRanges.rig(), 0.5) == {}
    assert R.stop_draws(RIG, rng, R.RandomizationRanges.rig2(), 0.5) == {}
    d = R.stop_draws(RIG2, np.random.default_rng(1), R.RandomizationRanges.rig2(), 0.5)
    u = np.random.default_rng(1).uniform(size=2)
    assert d["stop_stiffness_n_per_m"] == pytest.approx(5e5 * (0.4 + 3.6 * u[0]))
    zeta = 0.07 + 0.15 * u[1]
    assert d["stop_damping_n_s_per_m"] == pytest.approx(2 * zeta * math.sqrt(d["stop_stiffness_n_per_m"] * 0.5))


def test_bad_stop_ranges_are_refused_by_name():
    with pytest.raises(ValueError, match="stop_stiffness_n_per_m"):
        R.RandomizationRanges(stop_stiffness_n_per_m=(0.0, 2.0))
    with pytest.raises(ValueError, match="stop_damping_ratio"):
        R.RandomizationRanges(stop_damping_ratio=(-0.1, 0.2))


@pytest.mark.parametrize("env_id", ["ServoPneumatic-v0", "ServoPneumaticForce-v0"])
def test_env_takes_rig2_by_name_without_a_passivity_warning(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error", PassivityWarning)
        env = gym.make(env_id, nominal_params="rig2", ranges="rig2")
        env.reset(seed=5)
        for _ in range(20):
            env.step(np.zeros(2, np.float32))
        assert env.unwrapped.params.stop_stiffness_n_per_m >= 2e5
        env.close()
