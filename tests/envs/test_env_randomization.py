"""Domain randomization: pure, seeded, inside the documented ranges; nominal mode."""

import dataclasses
import re

import gymnasium as gym
import numpy as np
import pytest

from pneumatic_gym import ActuatorParams
from pneumatic_gym.envs import randomization as R

NOM = ActuatorParams.paper().replace(contact_stiffness_n_per_m=2e4, contact_damping_n_s_per_m=20.0)
RANGES = R.RandomizationRanges()


def test_pure_function_of_rng_state():
    a = R.randomize_params(NOM, np.random.default_rng(3), RANGES, contact=True)
    b = R.randomize_params(NOM, np.random.default_rng(3), RANGES, contact=True)
    assert a == b and a != NOM


def test_draws_inside_ranges():
    rng = np.random.default_rng(0)
    for _ in range(200):
        p = R.randomize_params(NOM, rng, RANGES, contact=True)
        for name in R.RANDOMIZED_FIELDS:
            lo, hi = getattr(RANGES, name)
            v, base = getattr(p, name), getattr(NOM, name)
            if name in R.SCALE:
                lo, hi = base * lo, base * hi
            elif name in R.OFFSET + R.CONTACT_OFFSET:
                lo, hi = base + lo, base + hi
            if name == "static_friction_n":
                lo = min(lo, p.coulomb_friction_n)
                hi = max(hi, p.coulomb_friction_n)
            assert lo - 1e-12 * abs(lo) <= v <= hi + 1e-12 * abs(hi), name
        assert p.static_friction_n >= p.coulomb_friction_n
        s = R.sample_sensor(rng, RANGES)
        assert RANGES.latency_steps[0] <= s.latency_steps <= RANGES.latency_steps[1]
        assert 0 <= s.pressure_noise_pa <= RANGES.pressure_noise_pa[1]


def test_position_task_keeps_no_environment():
    p = R.randomize_params(ActuatorParams.paper(), np.random.default_rng(1), RANGES, contact=False)
    assert p.contact_stiffness_n_per_m == ActuatorParams.paper().contact_stiffness_n_per_m


def test_every_range_is_commented_with_its_mode():
    import inspect

    src = inspect.getsource(R.RandomizationRanges)
    for f in dataclasses.fields(R.RandomizationRanges):
        line = next(ln for ln in src.splitlines() if ln.strip().startswith(f.name + ":"))
        assert re.search(r"# [=*+]U[{(]", line), line
        mode = re.search(r"# ([=*+])U", line).group(1)
        if f.name in R.SCALE + R.RIG_SCALE + R.STOP_SCALE:
            assert mode == "*", f.name
        elif f.name in R.OFFSET + R.CONTACT_OFFSET + R.RIG_OFFSET:
            assert mode == "+", f.name
        else:
            assert mode == "=", f.name


def test_env_reset_info_and_nominal_mode():
    env = gym.make("ServoPneumaticForce-v0")
    _, i1 = env.reset(seed=0)
    _, i2 = env.reset(seed=0)
    assert i1["params"] == i2["params"] and i1["sensor"] == i2["sensor"]
    nom = gym.make("ServoPneumaticForce-v0", randomize=False)
    _, i3 = nom.reset(seed=0)
    assert ActuatorParams.from_dict(i3["params"]) == nom.unwrapped.nominal_params
    assert i3["sensor"]["latency_steps"] == 0 and i3["sensor"]["position_noise_m"] == 0.0


def test_latency_delays_currents():
    env = gym.make("ServoPneumatic-v0", ranges=R.RandomizationRanges(latency_steps=(2, 2)))
    env.reset(seed=0)
    cur = [env.step(np.array([0.2 * (k + 1), 0.0], np.float32))[4]["currents_a"][0] for k in range(4)]
    assert cur == pytest.approx([0.0, 0.0, 0.1, 0.2])


def test_bad_ranges_rejected():
    with pytest.raises(ValueError):
        R.RandomizationRanges(load_mass_kg=(2.0, 1.0))
    with pytest.raises(ValueError):
        R.RandomizationRanges(latency_steps=(0, 1.5))
