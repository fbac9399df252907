"""Cascaded controller: the valve inversion against the simulator's forward valve model, the
estimator against least squares on exact data, the predict interface, closed-loop holds."""

import math

import gymnasium as gym
import numpy as np
import pytest

import pneumatic_gym  # noqa: F401
from pneumatic_gym import ActuatorParams
from pneumatic_gym.control import cascade_kernel
from pneumatic_gym.control.cascade import START, CascadeGains, CascadePolicy, plant_constants
from pneumatic_gym.envs import task_of
from pneumatic_gym.physics.orifice import gas_constants, iso6358_from_orifice, orifice_flow
from pneumatic_gym.physics.valve import port_area


def _constants(p=None):
    p = p or ActuatorParams.paper()
    return p, plant_constants(p, 1e-3, 0.5, False)


def _forward_flow(p, current_a, chamber_pa):
    """The simulator's valve at the static spool position 2 k_s x_s = K_sol i: flow into the chamber."""
    xs = p.solenoid_gain_n_per_a * current_a / (2 * p.spool_spring_n_per_m)
    area = port_area(xs, p.port_radius_m, p.spool_half_width_m, p.port_count)
    gc = gas_constants(p.heat_capacity_ratio, p.laminar_pressure_ratio)
    r, gam = p.gas_constant_j_per_kg_k, p.heat_capacity_ratio
    if xs > 0:
        m, _, _ = orifice_flow(
            p.inlet_discharge_coeff * area,
            p.supply_pressure_pa,
            p.supply_temperature_k,
            chamber_pa,
            p.ambient_temperature_k,
            r,
            gam,
            gc,
        )
        return m
    m, _, _ = orifice_flow(
        p.exhaust_discharge_coeff * area,
        chamber_pa,
        p.ambient_temperature_k,
        p.ambient_pressure_pa,
        p.ambient_temperature_k,
        r,
        gam,
        gc,
    )
    return -m


@pytest.mark.parametrize("chamber_pa", [1.5e5, 3.0e5, 4.5e5, 6.5e5])
@pytest.mark.parametrize("frac", [-0.8, -0.3, -0.05, 0.05, 0.3, 0.8])
def test_valve_inversion_reproduces_the_requested_flow(chamber_pa, frac):
    p, c = _constants()
    gc = gas_constants(p.heat_capacity_ratio, p.laminar_pressure_ratio)
    # the largest flow each way: ports fully open toward supply or exhaust
    full = p.port_count * math.pi * p.port_radius_m**2
    xs_max = p.spool_half_width_m + p.port_radius_m
    i_full = 2 * p.spool_spring_n_per_m * xs_max / p.solenoid_gain_n_per_a
    cap = _forward_flow(p, i_full if frac > 0 else -i_full, chamber_pa)
    assert port_area(xs_max, p.port_radius_m, p.spool_half_width_m, p.port_count) == pytest.approx(full)
    want = abs(frac) * abs(cap) * np.sign(frac)
    i = cascade_kernel._valve_current(want, chamber_pa, c, gc, 1e-6)
    assert np.sign(i) == np.sign(frac)
    assert _forward_flow(p, i, chamber_pa) == pytest.approx(want, rel=1e-6)


def test_valve_inversion_dead_band_and_ramp():
    p, c = _constants()
    gc = gas_constants(p.heat_capacity_ratio, p.laminar_pressure_ratio)
    assert cascade_kernel._valve_current(0.0, 3e5, c, gc, 0.01) == 0.0
    edge_current = 2 * p.spool_spring_n_per_m * (p.spool_half_width_m - p.port_radius_m) / p.solenoid_gain_n_per_a
    tiny = cascade_kernel._valve_current(1e-9, 3e5, c, gc, 0.01)
    assert 0.0 < tiny < edge_current  # inside the overlap: ramps to the port edge, opens nothing yet
    # a flow the pressures cannot drive (exhausting a chamber at ambient) opens fully that way
    xs_max = p.spool_half_width_m + p.port_radius_m
    assert cascade_kernel._valve_current(-1e-6, p.ambient_pressure_pa, c, gc, 0.01) == pytest.approx(
        -2 * p.spool_spring_n_per_m * xs_max / p.solenoid_gain_n_per_a
    )


def test_rls_recovers_mass_friction_and_bias_from_exact_data():
    st = np.zeros(cascade_kernel.NS)
    for a in range(3):
        st[cascade_kernel.S_P + 4 * a] = 1e9  # a flat prior: RLS then equals least squares
    m_true, fc_true, b_true = 0.7, 1.9, -0.4
    rng = np.random.default_rng(0)
    for _ in range(400):
        acc, v = rng.uniform(-20, 20), rng.uniform(-0.5, 0.5)
        phi = (acc, math.tanh(v / 0.01), 1.0)
        cascade_kernel._rls(st, *phi, m_true * phi[0] + fc_true * phi[1] + b_true * phi[2], 1.0)
    assert (st[cascade_kernel.S_M], st[cascade_kernel.S_FC], st[cascade_kernel.S_B]) == pytest.approx(
        (m_true, fc_true, b_true), rel=1e-6, abs=1e-9
    )


def test_preview_interpolates_through_the_nodes():
    meas = np.zeros(cascade_kernel.M_PREVIEW + 3)
    meas[cascade_kernel.M_REF], meas[cascade_kernel.M_PREVIEW :] = 0.0, [1.0, 2.0, 5.0]
    offsets = np.array([10, 20, 50])
    assert [cascade_kernel._preview(meas, offsets, s) for s in (0.0, 5.0, 10.0, 15.0, 35.0, 80.0)] == pytest.approx(
        [0.0, 0.5, 1.0, 1.5, 3.5, 5.0]
    )


def _meas_nodes(ref_now, nodes):
    meas = np.zeros(cascade_kernel.M_PREVIEW + 3)
    meas[cascade_kernel.M_REF], meas[cascade_kernel.M_PREVIEW :] = ref_now, nodes
    return meas, np.array([10, 20, 50])


def _target(ref_now, ref_prev, nodes, lead_steps, jump_lead_steps):
    st = np.zeros(cascade_kernel.NS)
    st[cascade_kernel.S_RPREV] = ref_prev
    meas, offsets = _meas_nodes(ref_now, nodes)
    return cascade_kernel._target(meas, st, offsets, lead_steps, jump_lead_steps)


def test_jump_lead_holds_a_held_reference_until_the_previewed_jump_is_that_close():
    # a jump between 20 and 50 steps ahead of a held level: held under a 15-step jump lead
    assert _target(0.0, 0.0, [0.0, 0.0, 1.0], 30.0, 15.0) == 0.0
    # once it lies within 20 steps (node 20 shows it) it enters as the plain preview does
    assert _target(0.0, 0.0, [0.0, 1.0, 1.0], 30.0, 25.0) == cascade_kernel._preview(
        *_meas_nodes(0.0, [0.0, 1.0, 1.0]), 30.0
    )
    # a moving reference (changed since the last step) always takes the plain preview: sines keep their lead
    assert _target(0.1, 0.0, [0.2, 0.3, 0.6], 30.0, 0.0) == pytest.approx(0.4)
    # a jump lead at or above the preview lead is the plain preview (version 0.1)
    assert _target(0.0, 0.0, [0.0, 0.0, 1.0], 30.0, 30.0) == pytest.approx(1.0 / 3.0)
    assert _target(0.0, 0.0, [0.0, 0.0, 0.0], 30.0, 0.0) == 0.0


def _step_response(jump_lead_s):
    """Nominal plant, noiseless: hold -20 mm, jump to +40 mm at 0.6 s; x [m] per 1 ms step."""
    env = gym.make("ServoPneumatic-v0", randomize=False)
    pol = CascadePolicy.from_env(env, CascadeGains(**{**START["position"], "jump_lead_s": jump_lead_s}))
    ref = np.where(np.arange(1200) < 600, -0.02, 0.04)
    obs, _ = env.reset(seed=0, options={"x0_m": -0.02, "reference": {"values": ref}})
    xs = []
    for k in range(700):
        act, _ = pol.predict(obs, episode_start=np.array([k == 0]))
        obs, _, _, _, info = env.step(act)
        xs.append(info["x_m"])
    return np.array(xs)


def test_zero_jump_lead_keeps_the_rod_on_its_level_until_the_jump():
    held, anticipating = _step_response(0.0), _step_response(0.05)
    np.testing.assert_array_equal(held[:500], anticipating[:500])  # far from the jump the laws agree
    # the plain preview (lead 30 ms) leaves the level before the jump, the held one does not
    assert anticipating[599] - (-0.02) > 2e-3
    assert abs(held[599] - (-0.02)) < 0.2e-3
    assert held[690] > 0.02  # and it still makes the move


def test_gains_validation_names_the_field():
    with pytest.raises(ValueError, match="omega_rad_s"):
        CascadeGains(omega_rad_s=0.0)
    with pytest.raises(ValueError, match="mean_pressure_frac"):
        CascadeGains(mean_pressure_frac=1.0)
    with pytest.raises(ValueError, match="preview_lead_s"):
        CascadeGains(preview_lead_s=0.2)
    with pytest.raises(ValueError, match="jump_lead_s"):
        CascadeGains(jump_lead_s=0.06)


@pytest.mark.parametrize("env_id", ["ServoPneumatic-v0", "ServoPneumaticForce-v0"])
def test_predict_single_batched_and_reset(env_id):
    task = task_of(env_id)
    env = gym.make(env_id, randomize=False)
    pol = CascadePolicy.from_env(env, CascadeGains(**START[task]))
    obs, _ = env.reset(seed=0)
    a1, state = pol.predict(obs, episode_start=np.array([True]))
    assert a1.shape == (2,) and a1.dtype == np.float32 and state is None and np.all(np.abs(a1) <= 1)
    batch = np.stack([obs, obs, obs])
    a3, _ = pol.predict(batch, episode_start=np.ones(3, bool))
    assert a3.shape == (3, 2)
    np.testing.assert_array_equal(a3[0], a3[1])  # same observation, same fresh state, same action
    for _ in range(20):
        a3, _ = pol.predict(batch, episode_start=np.array([False, True, False]))
    b, _ = pol.predict(batch[:1], episode_start=np.array([True]))  # a fresh controller on the same obs
    np.testing.assert_array_equal(a3[1], b[0])  # env 1 restarted every step


def _hold(env_id, options, n):
    env = gym.make(env_id, randomize=False)
    task = task_of(env_id)
    pol = CascadePolicy.from_env(env, CascadeGains(**START[task]))
    obs, _ = env.reset(seed=0, options=options)
    start = True
    for _ in range(n):
        act, _ = pol.predict(obs, episode_start=np.array([start]))
        start = False
        obs, _, term, _, info = env.step(act)
        assert not term
    return info


def test_hand_design_settles_a_position_step_on_the_nominal_plant():
    info = _hold("ServoPneumatic-v0", {"x0_m": -0.06, "reference": {"values": np.full(2100, 0.06)}}, 1500)
    assert abs(info["x_m"] - 0.06) < 1e-3  # a 120 mm step, within 1 mm after 1.5 s


def test_hand_design_approaches_and_holds_a_contact_force_on_the_nominal_plant():
    info = _hold("ServoPneumaticForce-v0", {"reference": {"values": np.full(2100, 15.0)}}, 1500)
    assert abs(info["force_n"] - 15.0) < 0.5  # from a gap to 15 N within 0.5 N after 1.5 s


def _push_kernel(ref_n=2.0):
    """Force-task kernel inputs for the push approach on the nominal plant: meas, state, g, c."""
    p = ActuatorParams.paper()
    c = plant_constants(p, 1e-3, 0.5, True)
    gains = CascadeGains(**{**START["force"], "approach_push": 1.0})
    meas = np.zeros((1, cascade_kernel.M_PREVIEW + 1))
    meas[0, cascade_kernel.M_P1] = meas[0, cascade_kernel.M_P2] = p.ambient_pressure_pa
    meas[0, cascade_kernel.M_REF] = meas[0, cascade_kernel.M_PREVIEW] = ref_n
    return meas, np.zeros((1, cascade_kernel.NS)), gains, c


def _step(meas, st, gains, c, start=False):
    act = np.zeros((1, 2))
    cascade_kernel.cascade_step(meas, np.array([int(start)]), st, gains.vector(), c, np.array([10]), act)


def test_push_approach_breakaway_force_grows_only_until_the_rod_moves():
    meas, st, gains, c = _push_kernel()
    _step(meas, st, gains, c, start=True)
    for _ in range(100):  # the rod stuck at x = 0: the breakaway integral of the ramp's lead grows
        _step(meas, st, gains, c)
    held = st[0, cascade_kernel.S_INT]
    assert held > 0 and st[0, cascade_kernel.S_MOVED] == 0
    meas[0, cascade_kernel.M_X] = 2 * cascade_kernel.MOVE_M  # the rod breaks away
    _step(meas, st, gains, c)
    assert st[0, cascade_kernel.S_MOVED] == 1
    frozen = st[0, cascade_kernel.S_INT]
    for _ in range(100):  # moving, still behind the ramp: the breakaway force is held, no longer grows
        _step(meas, st, gains, c)
    assert st[0, cascade_kernel.S_INT] == frozen and frozen >= held
    b_hat = st[0, cascade_kernel.S_B]
    meas[0, cascade_kernel.M_FORCE] = (
        1.5  # contact (> half the reference): the load carries on into the force integrator
    )
    _step(meas, st, gains, c)
    assert st[0, cascade_kernel.S_CONTACT] == 1
    ef_dt = (st[0, cascade_kernel.S_RF] - 1.5) * 1e-3  # the contact law's first integration, the same step
    assert st[0, cascade_kernel.S_INT] == pytest.approx(
        (b_hat + gains.ki_n_per_m_s * frozen) / gains.force_ki_1_per_s + ef_dt
    )


@pytest.mark.parametrize("contact_force_n", [0.0, 1.0])
def test_push_approach_rls_takes_no_data_once_a_contact_force_shows(contact_force_n):
    meas, st, gains, c = _push_kernel(ref_n=10.0)
    meas[0, cascade_kernel.M_V] = 0.1  # sliding: informative samples for the estimator
    _step(meas, st, gains, c, start=True)
    theta0 = st[0, [cascade_kernel.S_M, cascade_kernel.S_FC, cascade_kernel.S_B]].copy()
    meas[0, cascade_kernel.M_FORCE] = contact_force_n  # an impact (1 N, below the contact switch at 5 N) or free motion
    for k in range(20):
        meas[0, cascade_kernel.M_V] = 0.1 + 0.01 * k  # accelerating, as at an impact
        _step(meas, st, gains, c)
    theta = st[0, [cascade_kernel.S_M, cascade_kernel.S_FC, cascade_kernel.S_B]]
    if contact_force_n > cascade_kernel.TOUCH_N:
        np.testing.assert_array_equal(theta, theta0)  # bias (and mass, friction) frozen at the impact
        assert st[0, cascade_kernel.S_CONTACT] == 0  # still the approach: only the estimator is gated
    else:
        assert np.abs(theta - theta0).max() > 0  # free motion: the estimator learns


def test_ramp_approach_is_unchanged_by_the_push_option():
    meas, st, gains, c = _push_kernel()
    ramp = CascadeGains(**{**START["force"], "approach_push": 0.0})
    st2 = st.copy()
    _step(meas, st, ramp, c, start=True)
    _step(meas, st2, CascadeGains(**{k: v for k, v in START["force"].items() if k != "approach_push"}), c, start=True)
    np.testing.assert_array_equal(st, st2)  # 0 is the default: the shipped ramp law


def _balanced_meas(p) -> np.ndarray:
    """A rod at rest at x = 0 with p1 = 3 bar and p2 balancing it: no pneumatic force, the valves
    work in their linear range."""
    meas = np.zeros((1, cascade_kernel.M_PREVIEW + 1))
    meas[0, cascade_kernel.M_P1] = 3e5
    meas[0, cascade_kernel.M_P2] = (3e5 * p.area_cap_m2 - p.ambient_pressure_pa * p.area_rod_m2) / p.area_annulus_m2
    return meas


def _position_action(mass_estimate_kg: float, floor: float) -> np.ndarray:
    """The position law's first action after its start step, with the RLS mass estimate set."""
    p = ActuatorParams.paper()
    c = plant_constants(p, 1e-3, 0.5, False)
    gains = CascadeGains(**{**START["position"], "mass_floor_frac": floor})
    meas = _balanced_meas(p)
    meas[0, cascade_kernel.M_REF] = meas[0, cascade_kernel.M_PREVIEW] = (
        1e-3  # a 1 mm step: the law asks for an acceleration
    )
    st = np.zeros((1, cascade_kernel.NS))
    _step(meas, st, gains, c, start=True)
    st[0, cascade_kernel.S_M] = mass_estimate_kg  # the rod at rest: the RLS takes no data, the estimate stays
    act = np.zeros((1, 2))
    cascade_kernel.cascade_step(meas, np.array([0]), st, gains.vector(), c, np.array([10]), act)
    return act


def test_mass_floor_clips_the_estimate_at_the_given_fraction_of_the_piston_mass():
    m_p = ActuatorParams.paper().piston_mass_kg
    # an estimate below the floor acts as the floor itself; above it, as itself
    np.testing.assert_array_equal(_position_action(0.1 * m_p, 1.0), _position_action(m_p, 1.0))
    np.testing.assert_array_equal(_position_action(0.1 * m_p, 0.5), _position_action(0.5 * m_p, 0.5))
    assert np.all(np.abs(_position_action(m_p, 1.0)) < 1.0)  # not saturated: the mass term shows
    assert not np.array_equal(_position_action(0.5 * m_p, 0.5), _position_action(m_p, 1.0))
    assert CascadeGains().mass_floor_frac == 0.5  # version 0.1's clip: the residual policies' bases keep it


def test_valve_inversion_follows_iso6358_valves():
    """With ISO 6358 valves the inversion uses the c_d of the same choked flow: for the mapped
    default C it is the paper's c_d; for 1.5 C, 1.5 c_d."""
    p = ActuatorParams.paper()
    iso = p.replace(valve_flow_model=1.0)
    full = p.port_count * np.pi * p.port_radius_m**2
    c_map, _ = iso6358_from_orifice(p.inlet_discharge_coeff * full)
    iso = iso.replace(inlet_sonic_conductance_m3_per_s_pa=c_map, exhaust_sonic_conductance_m3_per_s_pa=1.5 * c_map)
    c = plant_constants(iso, 1e-3, 0.5, False)
    assert c[cascade_kernel.C_CDIN] == pytest.approx(p.inlet_discharge_coeff, rel=1e-12)
    assert c[cascade_kernel.C_CDEX] == pytest.approx(1.5 * p.inlet_discharge_coeff, rel=1e-12)
    np.testing.assert_array_equal(plant_constants(p, 1e-3, 0.5, False), _constants(p)[1])  # c_d form: as before


def _moving_action(**gains) -> np.ndarray:
    """The position law's second action for a rod at rest whose speed then reads 5 mm/s (below the
    RLS's threshold, so the mass estimate stays M_p and only the damping term sees the speed)."""
    p = ActuatorParams.paper()
    c = plant_constants(p, 1e-3, 0.5, False)
    g = CascadeGains(**{**START["position"], "mass_floor_frac": 1.0, "mass_init_kg": p.moving_mass_kg, **gains})
    meas = _balanced_meas(p)
    st = np.zeros((1, cascade_kernel.NS))
    _step(meas, st, g, c, start=True)
    meas[0, cascade_kernel.M_V] = 5e-3
    act = np.zeros((1, 2))
    cascade_kernel.cascade_step(meas, np.array([0]), st, g.vector(), c, np.array([10]), act)
    assert np.all(np.abs(act) < 1.0)  # not saturated: the damping term shows
    return act


def test_stiffness_damping_is_the_damping_ratio_of_the_whole_stiffness():
    # d = 1 damps M w^2 + k_x with ratio zeta: the same law as d = 0 with zeta' = zeta sqrt(1 + k_x / (M w^2))
    m, w, zeta, kx = ActuatorParams.paper().moving_mass_kg, 30.0, 0.8, 400.0
    base = {"omega_rad_s": w, "stiffness_n_per_m": kx, "friction_comp": 0.0}
    damped = _moving_action(**base, zeta=zeta, stiffness_damping=1.0)
    equivalent = _moving_action(**base, zeta=zeta * math.sqrt(1.0 + kx / (m * w * w)))
    np.testing.assert_allclose(damped, equivalent, rtol=1e-9)
    assert not np.allclose(damped, _moving_action(**base, zeta=zeta))
    # without a stiffness floor the option changes nothing (limiting case)
    no_kx = {**base, "stiffness_n_per_m": 0.0, "zeta": zeta}
    np.testing.assert_allclose(_moving_action(**no_kx, stiffness_damping=1.0), _moving_action(**no_kx), rtol=1e-12)
    assert CascadeGains().stiffness_damping == 0.0  # version 0.1's law by default


def test_stiffness_damping_takes_the_overshoot_out_of_a_light_rods_step():
    # nominal plant: no load, so k_x dominates M w^2. With a fast prefilter (nearly the raw step)
    # the loop is the second-order M x'' + C x' + K x with K = M w^2 + k_x and C = 2 zeta w M (d = 0)
    # or 2 zeta sqrt(M K) (d = 1): overshoot exp(-pi z / sqrt(1 - z^2)) at z = C / (2 sqrt(M K)).
    m, w, kx = ActuatorParams.paper().moving_mass_kg, 30.0, 400.0
    z0 = 2 * w * m / (2 * math.sqrt(m * (m * w * w + kx)))

    def overshoot(d):
        env = gym.make("ServoPneumatic-v0", randomize=False)
        g = {**START["position"], "stiffness_n_per_m": kx, "omega_rad_s": w, "zeta": 1.0}
        pol = CascadePolicy.from_env(env, CascadeGains(**{**g, "prefilter_rad_s": 200.0, "stiffness_damping": d}))
        obs, _ = env.reset(seed=0, options={"x0_m": -0.02, "reference": {"values": np.full(800, 0.02)}})
        xs = []
        for k in range(800):
            act, _ = pol.predict(obs, episode_start=np.array([k == 0]))
            obs, _, _, _, info = env.step(act)
            xs.append(info["x_m"])
        return (max(xs) - 0.02) / 0.04

    assert overshoot(0.0) == pytest.approx(math.exp(-math.pi * z0 / math.sqrt(1 - z0 * z0)), abs=0.08)
    assert overshoot(1.0) < 0.05  # critically damped: no overshoot beyond the friction's and lags'
