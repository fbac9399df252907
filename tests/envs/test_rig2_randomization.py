"""The rig v2 distribution: the ``rig2`` preset is the rig preset with a bumper whose numbers are
those of its sources; ``RandomizationRanges.rig2()`` draws the bumper's stiffness and damping
ratio, and nothing else changes the rng stream of earlier profiles."""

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


@pytest.mark.parametrize("nominal", [RIG, RIG2])
def test_profiles_without_stop_ranges_draw_as_before(nominal):
    """The rig profile on either preset consumes exactly rig v1's draws and leaves the stops."""
    a, b = np.random.default_rng(9), np.random.default_rng(9)
    p = R.randomize_params(nominal, a, R.RandomizationRanges.rig(), contact=False)
    R.randomize_params(RIG, b, R.RandomizationRanges.rig(), contact=False)
    assert a.uniform() == b.uniform()
    assert p.stop_stiffness_n_per_m == nominal.stop_stiffness_n_per_m
    assert p.stop_damping_n_s_per_m == nominal.stop_damping_n_s_per_m


def test_rigid_nominal_takes_no_stop_draw():
    """A rigid stop has no stiffness to scale: the rig2 ranges draw nothing on the rig v1 preset."""
    a, b = np.random.default_rng(2), np.random.default_rng(2)
    p = R.randomize_params(RIG, a, R.RandomizationRanges.rig2(), contact=False)
    R.randomize_params(RIG, b, R.RandomizationRanges.rig(), contact=False)
    assert a.uniform() == b.uniform() and p.stop_stiffness_n_per_m == 0.0 and p.stop_damping_n_s_per_m == 0.0


def test_rig2_draws_follow_the_drawn_mass():
    """k_hs = 5e5 x U(0.4, 4); c_hs = 2 zeta sqrt(k_hs M) with zeta in [0.07, 0.22] of the episode's mass."""
    rng, ranges = np.random.default_rng(0), R.RandomizationRanges.rig2()
    zetas, ks = [], []
    for _ in range(300):
        p = R.randomize_params(RIG2, rng, ranges, contact=False)
        m = p.piston_mass_kg + p.load_mass_kg
        ks.append(p.stop_stiffness_n_per_m)
        zetas.append(p.stop_damping_n_s_per_m / (2 * math.sqrt(p.stop_stiffness_n_per_m * m)))
    assert 2e5 * (1 - 1e-12) <= min(ks) and max(ks) <= 2e6 * (1 + 1e-12)
    assert 0.07 - 1e-12 <= min(zetas) and max(zetas) <= 0.22 + 1e-12
    assert max(ks) > 1.5e6 and min(ks) < 4e5 and max(zetas) > 0.2 and min(zetas) < 0.09  # the box is covered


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
