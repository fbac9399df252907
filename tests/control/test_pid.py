"""PID controller: closed forms of each term, anti-windup, resets, dead band, predict shapes."""

import numpy as np
import pytest

from pneumatic_gym import ActuatorParams
from pneumatic_gym.control.pid import PID, PIDGains, PIDPolicy, antagonistic, deadband_current_a

H = 1e-3


def test_deadband_current_from_params():
    p = ActuatorParams.paper()
    # 2 k_s (p_w - R_h) / K_sol
    expected = 2 * p.spool_spring_n_per_m * (p.spool_half_width_m - p.port_radius_m) / p.solenoid_gain_n_per_a
    assert deadband_current_a(p) == pytest.approx(expected)
    assert deadband_current_a(p.replace(spool_half_width_m=p.port_radius_m)) == 0.0


def test_proportional_and_integral_terms():
    pid = PID(PIDGains(kp=10.0, ki=100.0, kd=0.0), H)
    u = [pid.step(0.01, 0.0)[0] for _ in range(5)]
    # u_k = kp e + ki e h k (integral updated after the output)
    assert u == pytest.approx([0.1 + 100 * 0.01 * H * k for k in range(5)])


def test_filtered_derivative_on_measurement():
    tf = 2e-3
    pid = PID(PIDGains(kp=0.0, ki=0.0, kd=0.1, derivative_filter_s=tf), H)
    pid.step(0.0, 0.0)
    a = tf / (tf + H)
    # a ramp y = c t: the filtered derivative converges to -kd c
    c = 0.05
    us = [pid.step(0.0, c * H * k)[0] for k in range(1, 200)]
    assert us[0] == pytest.approx(-0.1 * (1 - a) * c)
    assert us[-1] == pytest.approx(-0.1 * c, rel=1e-6)
    # no derivative kick from a reference step
    pid2 = PID(PIDGains(kp=0.0, ki=0.0, kd=0.1), H)
    pid2.step(0.0, 0.0)
    assert pid2.step(1.0, 0.0)[0] == 0.0


def test_anti_windup_and_saturation():
    g = PIDGains(kp=1.0, ki=1000.0, kd=0.0)
    pid = PID(g, H)
    us = [pid.step(0.5, 0.0)[0] for _ in range(2000)]  # e = 0.5: saturated for 2 s
    assert us[-1] == 1.0
    # the integral grows by h ki e = 0.5 per step until kp e + I reaches 1 -> stops at 0.5 + 0.5
    assert pid.integral[0] == pytest.approx(1.0)
    # without anti-windup I would reach ki e t = 1000; with it the output follows the
    # error's reversal at once: kp e + I = -0.5 + 1.0 - 0.5 (one step of integration)
    assert pid.step(-0.5, 0.0)[0] == pytest.approx(0.5)
    # a saturated P action with ki = 0 leaves no integral behind
    pid0 = PID(PIDGains(kp=100.0, ki=0.0, kd=0.0), H)
    for _ in range(100):
        pid0.step(1.0, 0.0)
    assert pid0.integral[0] == 0.0


def test_reset_per_env():
    pid = PID(PIDGains(kp=0.0, ki=100.0, kd=0.0), H, n_envs=2)
    for _ in range(10):
        pid.step(np.array([1.0, 1.0]), np.zeros(2))
    pid.reset(np.array([True, False]))
    assert pid.integral[0] == 0.0 and pid.integral[1] > 0.0


def test_deadband_compensation_is_continuous_and_odd():
    pid = PID(PIDGains(kp=1.0, ki=0.0, kd=0.0, deadband_ramp=0.01), H, deadband=0.06)
    u = np.array([-1.0, -0.5, -0.01, -0.005, 0.0, 0.005, 0.01 - 1e-12, 0.01, 0.5, 1.0])
    c = pid.compensate(u)
    assert c == pytest.approx(-pid.compensate(-u))
    assert c[4] == 0.0 and c[-1] == 1.0
    assert c[8] == pytest.approx(0.06 + 0.94 * 0.5)
    assert c[6] == pytest.approx(c[7])  # continuous at the ramp end


def test_antagonistic_mapping():
    a = antagonistic(np.array([0.3, -1.0]))
    assert a.shape == (2, 2) and a.dtype == np.float32
    np.testing.assert_allclose(a, [[0.3, -0.3], [-1.0, 1.0]], rtol=1e-6)


def _policy():
    layout = {"x": slice(0, 1), "v": slice(1, 2), "ref": slice(2, 3)}
    scale = {"x": 0.1, "v": 1.0, "ref": 0.1}
    return PIDPolicy(PIDGains(kp=10.0, ki=50.0, kd=0.0), layout, scale, "x", H, 0.0)


def test_predict_single_and_batched():
    pol = _policy()
    act, state = pol.predict(np.array([0.0, 0.0, 0.1], np.float32), episode_start=np.array([True]))
    assert act.shape == (2,) and state is None
    assert act[0] == pytest.approx(10.0 * 0.01) and act[1] == pytest.approx(-act[0])
    obs = np.array([[0.0, 0.0, 0.1], [0.0, 0.0, -0.1], [0.0, 0.0, 0.0]], np.float32)
    acts, _ = pol.predict(obs, episode_start=np.ones(3, bool))
    assert acts.shape == (3, 2)
    for _ in range(5):
        acts2, _ = pol.predict(obs, episode_start=np.array([False, True, False]))
    # env 1 was reset every step: no integral; env 0 integrated
    assert acts2[1, 0] == pytest.approx(-0.1) and acts2[0, 0] > 0.1


def test_tuned_pid_holds_a_step_on_the_nominal_plant():
    import gymnasium as gym

    import pneumatic_gym  # noqa: F401

    env = gym.make("ServoPneumatic-v0", randomize=False)
    pol = PIDPolicy.from_env(env)
    p = env.unwrapped.nominal_params
    assert pol.pid.deadband == pytest.approx(deadband_current_a(p) / 0.5)
    obs, _ = env.reset(seed=0, options={"x0_m": -0.06, "reference": {"values": np.full(2100, 0.06)}})
    start = True
    for _ in range(1500):
        act, _ = pol.predict(obs, episode_start=np.array([start]))
        start = False
        obs, _, term, _, info = env.step(act)
        assert not term
    assert abs(info["x_m"] - 0.06) < 2e-3  # a 120 mm step, settled to 2 mm after 1.5 s
    # a new episode resets the controller: the first action again sees no integral
    obs, _ = env.reset(seed=0, options={"x0_m": 0.0, "reference": {"values": np.full(2100, 0.0)}})
    act, _ = pol.predict(obs, episode_start=np.array([True]))
    assert act == pytest.approx(np.zeros(2), abs=1e-6)
