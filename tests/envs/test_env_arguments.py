"""The env's arguments have one source, TaskSpec: the docstring table and the signature follow it."""

import inspect
import textwrap
from dataclasses import fields

import gymnasium as gym
import pytest

from pneumatic_gym.envs.servo_env import ServoPneumaticEnv
from pneumatic_gym.envs.task import TaskSpec, arguments_table, make_spec


def test_docstring_arguments_table_is_generated_from_taskspec():
    doc = textwrap.dedent(ServoPneumaticEnv.__doc__)
    assert arguments_table() in doc, "paste pneumatic_gym.envs.task.arguments_table() into the env docstring"


def test_signature_lists_every_taskspec_field_with_its_default():
    sig = inspect.signature(ServoPneumaticEnv)
    spec = TaskSpec()
    names = [f.name for f in fields(TaskSpec)]
    assert list(sig.parameters) == ["render_mode", *names]
    for name in names:
        default = sig.parameters[name].default
        if name != "nominal_params":
            assert default == getattr(spec, name), name


def test_unknown_argument_raises_and_known_ones_reach_the_spec():
    with pytest.raises(TypeError):
        make_spec(tracking_wieght=1.0)
    with pytest.raises(TypeError):
        gym.make("ServoPneumatic-v0", no_such_arg=1)
    env = gym.make("ServoPneumatic-v0", air_weight=0.5, preview_steps=[5, 7])
    spec = env.unwrapped.spec_task
    assert spec.weights.air == 0.5 and spec.preview_steps == (5, 7)
    env.close()


def test_json_forms_of_ranges_and_reference_name_an_unknown_or_bad_field():
    with pytest.raises(ValueError, match=r"ranges: unknown randomization field\(s\) \['load_mas_kg'\]"):
        make_spec(ranges={"load_mas_kg": [0.0, 1.0]})
    with pytest.raises(ValueError, match="load_mass_kg"):
        make_spec(ranges={"load_mass_kg": 1.0})  # a pair is needed
    with pytest.raises(ValueError, match=r"ReferenceConfig: unknown field\(s\) \['hold'\]"):
        make_spec(reference={"hold": [0.2, 0.8]})
    spec = make_spec(ranges={"load_mass_kg": [0.0, 0.5]}, reference={"hold_s": [0.3, 0.6]})
    assert spec.ranges.load_mass_kg == (0.0, 0.5) and spec.reference.hold_s == (0.3, 0.6)


@pytest.mark.parametrize("env_id", ["ServoPneumatic-v0", "ServoPneumaticForce-v0"])
def test_control_dt_of_a_registered_id_is_the_envs_own(env_id):
    from pneumatic_gym.envs import control_dt_s

    env = gym.make(env_id)
    assert control_dt_s(env_id) == env.unwrapped.control_dt_s == 1e-3
    env.close()
    with pytest.raises(ValueError, match="valid"):
        control_dt_s("ServoPneumatic-v9")
