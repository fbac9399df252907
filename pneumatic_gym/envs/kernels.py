"""The env's two numba crossings around the physics kernel (no physics here).

``pre_step`` validates, clips and delays the actions and writes the valve currents;
``post_step`` runs, row by row, the sensor models (the episode's pre-drawn noise, encoder,
pressure lag), the observation assembly and the reward law (``rewards.reward_terms``), all
inlined into one compiled loop, so an env step crosses into numba twice whatever N is.
Both work on N rows, so the single env (N = 1) and the batched env run the same compiled
code and agree bit for bit. Calling a kernel of another file is safe for the cache: the
cache is keyed on the whole package's sources (``pneumatic_gym.jit``).
"""

from __future__ import annotations

import numpy as np

from .. import layout as L
from ..jit import njit, njit_inline
from .rewards import reward_terms

# Index sets of the env arrays. Each is a tuple of names (the documentation and the source of
# the constants, which numba reads as compile-time integers); the prefix names the array.

COUNTER_FIELDS = ("step", "head", "latency")
"""``counters[N, N_CNT]`` (int64): index k into the reference program, write index of the
action-latency ring, latency [control steps]."""
CNT_STEP, CNT_HEAD, CNT_LATENCY = range(len(COUNTER_FIELDS))
N_CNT = len(COUNTER_FIELDS)

EPISODE_FIELDS = ("mair_kg",)
"""``episode_values[N, N_EP + Q]`` (float64): the supply-air integral at the last step [kg],
then the Q privileged values (SI) of the observation."""
(EP_MAIR,) = range(len(EPISODE_FIELDS))
N_EP = len(EPISODE_FIELDS)

CONFIG_FIELDS = (
    "max_current_a",
    "tracking_weight",
    "action_rate_weight",
    "air_weight",
    "error_max",
    "air_reference_kg",
    "force_task",
    "obs_bound",
    "kernel_weight",
    "kernel_scale",
)
"""``config[N_CFG]`` (float64), shared by all rows: current at action 1 [A], the reward
weights, e_max [m or N], the air drawn at the reference flow in one control step [kg],
1.0 for the force task, the observation clip bound, the sharp kernel's share and width."""
(CFG_IMAX, CFG_WTRACK, CFG_WRATE, CFG_WAIR, CFG_EMAX, CFG_AIRKG, CFG_FORCE, CFG_BOUND, CFG_KERNEL, CFG_KSCALE) = range(
    len(CONFIG_FIELDS)
)
N_CFG = len(CONFIG_FIELDS)

OUTPUT_FIELDS = (
    "tracking",
    "action_rate",
    "air",
    "reward",
    "x_m",
    "v_m_per_s",
    "ref",
    "error",
    "force_n",
    "air_kg",
    "p1_pa",
    "p2_pa",
    "i1_a",
    "i2_a",
    "fault",
)
"""``outputs[N, N_OUT]`` (float64) of :func:`post_step`: the reward terms and the reward, then
the info values (true state, SI; ``error`` = ref - true y)."""
(
    OUT_TRACK,
    OUT_RATE,
    OUT_AIR,
    OUT_REWARD,
    OUT_X,
    OUT_V,
    OUT_REF,
    OUT_ERR,
    OUT_FORCE,
    OUT_AIRKG,
    OUT_P1,
    OUT_P2,
    OUT_I1,
    OUT_I2,
    OUT_FAULT,
) = range(len(OUTPUT_FIELDS))
N_OUT = len(OUTPUT_FIELDS)

SENSOR_MODEL_FIELDS = ("resolution_m", "lag_gain")
"""``sensor_models[N, N_SENSOR]`` (float64): encoder quantum of x [m] (0 = off), gain
1 - exp(-dt/tau) of the first-order pressure sensors per control step (1 = off)."""
SM_RESOLUTION, SM_LAG_GAIN = range(len(SENSOR_MODEL_FIELDS))
N_SENSOR = len(SENSOR_MODEL_FIELDS)

MEASUREMENT_FIELDS = ("x", "v", "p1", "p2", "force", "ref", "error", "a1", "a2", "t1", "t2", "xs1", "xs2")
"""The measurement vector (SI, with the episode's noise on x, v, p1, p2, force) that
``obs_index`` gathers into the observation; then the preview values, then the privileged ones."""
(
    MEAS_X,
    MEAS_V,
    MEAS_P1,
    MEAS_P2,
    MEAS_FORCE,
    MEAS_REF,
    MEAS_ERR,
    MEAS_A1,
    MEAS_A2,
    MEAS_T1,
    MEAS_T2,
    MEAS_XS1,
    MEAS_XS2,
) = range(len(MEASUREMENT_FIELDS))
MEAS_PREVIEW = len(MEASUREMENT_FIELDS)


@njit
def pre_step(actions, ring, counters, currents, config):
    """Clip actions to [-1, 1], push them into the latency ring, write the delayed currents [A].

    Returns -1 when every action is finite, else the first bad row (nothing written then).
    """
    n = actions.shape[0]
    for i in range(n):
        for j in range(2):
            if not np.isfinite(actions[i, j]):
                return i
    d = ring.shape[1]
    for i in range(n):
        head = (counters[i, CNT_HEAD] + 1) % d
        counters[i, CNT_HEAD] = head
        for j in range(2):
            ring[i, head, j] = min(max(actions[i, j], -1.0), 1.0)
        src = (head - counters[i, CNT_LATENCY]) % d
        currents[i, 0] = ring[i, src, 0] * config[CFG_IMAX]
        currents[i, 1] = ring[i, src, 1] * config[CFG_IMAX]
    return -1


@njit_inline
def sense(r, s, nz, f_true, ref, sensor_model, lag, step, force_task):
    """Sensor models of one row: the measured x, v, p1, p2 and force (true value, lag, noise,
    encoder counts) into ``r``, then ref and the measured error. ``lag`` (the row's two
    lagged pressures [Pa]) restarts at the true pressures when step = 0 (reset)."""
    r[MEAS_X] = s[L.X] + nz[0]
    res = sensor_model[SM_RESOLUTION]
    if res > 0.0:  # encoder: the reading is a whole number of counts
        r[MEAS_X] = np.round(r[MEAS_X] / res) * res
    r[MEAS_V] = s[L.V] + nz[1]
    gain = sensor_model[SM_LAG_GAIN]
    if gain < 1.0:  # first-order pressure sensors; the noise is added after the lag
        for j, li in ((0, L.P1), (1, L.P2)):
            pl = lag[j]
            lag[j] = s[li] if step == 0 else pl + gain * (s[li] - pl)
        r[MEAS_P1] = lag[0] + nz[2]
        r[MEAS_P2] = lag[1] + nz[3]
    else:
        r[MEAS_P1] = s[L.P1] + nz[2]
        r[MEAS_P2] = s[L.P2] + nz[3]
    r[MEAS_FORCE] = f_true + nz[4]
    r[MEAS_REF] = ref
    r[MEAS_ERR] = ref - (r[MEAS_FORCE] if force_task else r[MEAS_X])


@njit_inline
def assemble_obs(r, s, action, max_current, refs, k, offsets, episode_values, obs_index, obs_inv_scale, bound, obs):
    """Observation assembly of one row: the rest of the measurement vector ``r`` (commanded
    currents, temperatures, spools, preview, privileged values), then ``obs`` = the fields
    ``obs_index`` names, scaled and clipped to +-bound."""
    r[MEAS_A1] = action[0] * max_current
    r[MEAS_A2] = action[1] * max_current
    r[MEAS_T1] = s[L.T1]
    r[MEAS_T2] = s[L.T2]
    r[MEAS_XS1] = s[L.XS1]
    r[MEAS_XS2] = s[L.XS2]
    npv = offsets.shape[0]
    for j in range(npv):
        r[MEAS_PREVIEW + j] = refs[k + offsets[j]]
    for j in range(episode_values.shape[0] - N_EP):
        r[MEAS_PREVIEW + npv + j] = episode_values[N_EP + j]
    for j in range(obs_index.shape[0]):
        obs[j] = min(max(r[obs_index[j]] * obs_inv_scale[j], -bound), bound)


@njit_inline
def write_outputs(o, terms, s, ref, e, f_true, m_air, currents):
    """One row of ``outputs``: the reward terms and the reward, then the info values (true state)."""
    o[OUT_TRACK], o[OUT_RATE], o[OUT_AIR], o[OUT_REWARD] = terms
    o[OUT_X] = s[L.X]
    o[OUT_V] = s[L.V]
    o[OUT_REF] = ref
    o[OUT_ERR] = e
    o[OUT_FORCE] = f_true
    o[OUT_AIRKG] = m_air
    o[OUT_P1] = s[L.P1]
    o[OUT_P2] = s[L.P2]
    o[OUT_I1] = currents[0]
    o[OUT_I2] = currents[1]
    o[OUT_FAULT] = s[L.FAULT]


@njit
def post_step(
    states,
    diags,
    currents,
    refs,
    noise,
    sensor_models,
    pressure_lag,
    ring,
    counters,
    episode_values,
    offsets,
    obs_index,
    obs_inv_scale,
    config,
    step,
    obs,
    outputs,
):
    """Observation obs[N, M] (float32) and outputs[N, N_OUT] (reward terms, info values).

    step = 1 after a control step (advances the reference index, books the air drawn);
    step = 0 only observes (reset). Per row, in sequence: :func:`sense` (sensor models),
    :func:`assemble_obs` (observation), :func:`~pneumatic_gym.envs.rewards.reward_terms`
    (from the true state, not the measurement), :func:`write_outputs`.
    ``sensor_models[N, N_SENSOR]``: encoder resolution [m] (0 = off) and pressure-lag gain
    per control step (1 = off); ``pressure_lag[N, 2]``: the lagged pressures [Pa]. Off, both
    leave the measurement exactly as without them.
    """
    d = ring.shape[1]
    r = np.empty(MEAS_PREVIEW + offsets.shape[0] + episode_values.shape[1] - N_EP)
    force_task = config[CFG_FORCE] > 0.0
    for i in range(states.shape[0]):
        s = states[i]
        k = counters[i, CNT_STEP] + step
        counters[i, CNT_STEP] = k
        f_true = diags[i, L.D_CONTACT]
        ref = refs[i, k]
        sense(r, s, noise[i, k], f_true, ref, sensor_models[i], pressure_lag[i], step, force_task)
        head = counters[i, CNT_HEAD]
        prev = (head - 1) % d
        assemble_obs(
            r, s, ring[i, head], config[CFG_IMAX], refs[i], k, offsets, episode_values[i],
            obs_index, obs_inv_scale, config[CFG_BOUND], obs[i],
        )  # fmt: skip
        m_air = (s[L.MAIR] - episode_values[i, EP_MAIR]) if step else 0.0
        episode_values[i, EP_MAIR] = s[L.MAIR]
        e = ref - (f_true if force_task else s[L.X])
        terms = reward_terms(
            e, ring[i, head, 0] - ring[i, prev, 0], ring[i, head, 1] - ring[i, prev, 1], m_air,
            config[CFG_WTRACK], config[CFG_KERNEL], config[CFG_KSCALE], config[CFG_EMAX],
            config[CFG_WRATE], config[CFG_WAIR], config[CFG_AIRKG],
        )  # fmt: skip
        write_outputs(outputs[i], terms, s, ref, e, f_true, m_air, currents[i])
