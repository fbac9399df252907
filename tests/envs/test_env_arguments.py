"""The env's arguments have one source, TaskSpec: the docstring table and the signature follow it."""

import inspect
import textwrap
from dataclasses import fields

import gymnasium as gym
import numpy as np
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


def _fields_of(kind: str) -> list[str]:
    return [f.name for f in fields(TaskSpec) if f.type == kind]


def test_every_bool_and_float_argument_is_type_checked():
    """A string (or a number for a bool) raises ValueError naming the argument and its type;
    ``randomize="False"`` must not read as True."""
    bools, floats = _fields_of("bool"), _fields_of("float")
    assert "randomize" in bools and "control_dt_s" in floats and "contact_stiffness_n_per_m" in floats
    for name in bools:
        for bad in ("False", 0, None):
            with pytest.raises(ValueError, match=rf"^{name} = .*expected a bool"):
                make_spec(**{name: bad})
    for name in floats:
        for bad in ("0.001", None, float("nan"), True):
            with pytest.raises(ValueError, match=rf"^{name} = .*expected a finite number"):
                make_spec(**{name: bad})
    with pytest.raises(ValueError, match="randomize"):
        gym.make("ServoPneumatic-v0", randomize="False")
    spec = make_spec(
        randomize=np.False_, include_spools=True, max_current_a=np.float32(0.4), contact_damping_n_s_per_m=20
    )
    assert spec.randomize is False and spec.include_spools is True


def test_sequence_arguments_are_type_checked():
    for bad in ([], [True], ["10"], [10.0], "10"):
        with pytest.raises(ValueError, match="preview_steps"):
            make_spec(preview_steps=bad)
    for bad in (("2", 30.0), (2.0,), 30.0, (2.0, float("inf"))):
        with pytest.raises(ValueError, match="force_range_n"):
            make_spec(force_range_n=bad)
    assert make_spec(preview_steps=np.array([5, 9]), force_range_n=[1, 20]).preview_steps == (5, 9)


def test_reward_weight_errors_name_the_argument():
    for name in ("tracking_weight", "action_rate_weight", "air_weight", "tracking_kernel_weight"):
        with pytest.raises(ValueError, match=rf"^{name} = -1"):
            make_spec(**{name: -1.0})


def test_vector_env_arguments_are_type_checked():
    for kw, name in (
        ({"parallel": "False"}, "parallel"),
        ({"max_episode_steps": True}, "max_episode_steps"),
        ({"render_envs": ["0"]}, "render_envs"),
        ({"randomize": "False"}, "randomize"),
    ):
        with pytest.raises(ValueError, match=name):
            gym.make_vec("ServoPneumatic-v0", num_envs=2, **kw)


def test_a_step_too_large_for_the_nominal_plant_warns_at_construction():
    """The issue's case (stiff, heavily damped bristles at their range edges, a 1e-8 m^3 dead volume,
    5 MPa supply; simulate() there ends 36 mm off) at the default 100 us step: the env
    must say so when it is built; the paper preset at the default step stays silent."""
    import warnings

    from pneumatic_gym import AccuracyWarning, ActuatorParams

    stiff = ActuatorParams.paper().replace(
        bristle_stiffness_n_per_m=1e9, bristle_damping_n_s_per_m=1e6, dead_volume_1_m3=1e-8, supply_pressure_pa=5e6
    )
    with pytest.warns(AccuracyWarning, match="sim_dt|dt_s|step"):
        gym.make("ServoPneumatic-v0", nominal_params=stiff, randomize=False).close()
    with warnings.catch_warnings():
        warnings.simplefilter("error", AccuracyWarning)
        gym.make("ServoPneumatic-v0").close()
