"""The env's two numba crossings around the physics kernel (no physics here).

``pre_step`` validates, clips and delays the actions and writes the valve currents;
``post_step`` measures (adds the episode's pre-drawn noise), builds the observation and the
reward terms. Both work on N rows, so the single env (N = 1) and the batched env run the
same compiled code and agree bit for bit. Self-contained on purpose: numba's cache does
not notice edits to jitted functions in other files.
"""
from __future__ import annotations

import numpy as np

from .. import layout as L
from .._jit import njit

# ints[N, NI] columns
I_K, I_HEAD, I_LAT = 0, 1, 2
NI = 3
# envf[N, NF0 + Q] columns (then the privileged values)
F_MAIR = 0
NF0 = 1
# cfg[] entries
C_IMAX, C_WTRACK, C_WRATE, C_WAIR, C_EMAX, C_AIRKG, C_FORCE, C_BOUND, C_KERNEL, C_KSCALE = range(10)
NC = 10
# out[N, NO] columns
O_TRACK, O_RATE, O_AIR, O_REWARD, O_X, O_V, O_REF, O_ERR, O_FORCE, O_AIRKG, O_P1, O_P2, O_I1, O_I2, O_FAULT = range(15)
NO = 15
# raw measurement vector R (SI) gathered into the observation by ``sel``
R_X, R_V, R_P1, R_P2, R_FORCE, R_REF, R_ERR, R_A1, R_A2, R_T1, R_T2, R_XS1, R_XS2 = range(13)
R_PREVIEW = 13  # then len(offsets) preview values, then the privileged values


@njit
def pre_step(actions, ring, ints, currents, cfg):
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
        head = (ints[i, I_HEAD] + 1) % d
        ints[i, I_HEAD] = head
        for j in range(2):
            ring[i, head, j] = min(max(actions[i, j], -1.0), 1.0)
        src = (head - ints[i, I_LAT]) % d
        currents[i, 0] = ring[i, src, 0] * cfg[C_IMAX]
        currents[i, 1] = ring[i, src, 1] * cfg[C_IMAX]
    return -1


@njit
def post_step(states, diags, currents, refs, noise, ring, ints, envf, offsets, sel, inv, cfg, step, obs, out):
    """Observation obs[N, M] (float32) and out[N, NO] (reward terms, info values).

    step = 1 after a control step (advances the reference index, books the air drawn);
    step = 0 only observes (reset).
    """
    n = states.shape[0]
    d = ring.shape[1]
    npv = offsets.shape[0]
    nq = envf.shape[1] - NF0
    r = np.empty(R_PREVIEW + npv + nq)
    bound = cfg[C_BOUND]
    for i in range(n):
        s = states[i]
        k = ints[i, I_K] + step
        ints[i, I_K] = k
        nz = noise[i, k]
        f_true = diags[i, L.D_CONTACT]
        ref = refs[i, k]
        y_true = f_true if cfg[C_FORCE] > 0.0 else s[L.X]
        r[R_X] = s[L.X] + nz[0]
        r[R_V] = s[L.V] + nz[1]
        r[R_P1] = s[L.P1] + nz[2]
        r[R_P2] = s[L.P2] + nz[3]
        r[R_FORCE] = f_true + nz[4]
        r[R_REF] = ref
        r[R_ERR] = ref - (r[R_FORCE] if cfg[C_FORCE] > 0.0 else r[R_X])
        head = ints[i, I_HEAD]
        prev = (head - 1) % d
        r[R_A1] = ring[i, head, 0] * cfg[C_IMAX]
        r[R_A2] = ring[i, head, 1] * cfg[C_IMAX]
        r[R_T1] = s[L.T1]
        r[R_T2] = s[L.T2]
        r[R_XS1] = s[L.XS1]
        r[R_XS2] = s[L.XS2]
        for j in range(npv):
            r[R_PREVIEW + j] = refs[i, k + offsets[j]]
        for j in range(nq):
            r[R_PREVIEW + npv + j] = envf[i, NF0 + j]
        for j in range(sel.shape[0]):
            obs[i, j] = min(max(r[sel[j]] * inv[j], -bound), bound)
        # reward terms (true state, not the noisy measurement)
        err = ref - y_true
        lin = max(0.0, 1.0 - abs(err) / cfg[C_EMAX])
        if cfg[C_KERNEL] > 0.0:  # the sharp kernel (off by default: then exactly the linear term)
            lin = (1.0 - cfg[C_KERNEL]) * lin + cfg[C_KERNEL] * np.exp(-abs(err) / cfg[C_KSCALE])
        track = cfg[C_WTRACK] * lin
        da1 = ring[i, head, 0] - ring[i, prev, 0]
        da2 = ring[i, head, 1] - ring[i, prev, 1]
        rate = -cfg[C_WRATE] * 0.5 * (da1 * da1 + da2 * da2)
        air_kg = (s[L.MAIR] - envf[i, F_MAIR]) if step else 0.0
        envf[i, F_MAIR] = s[L.MAIR]
        air = -cfg[C_WAIR] * air_kg / cfg[C_AIRKG]
        o = out[i]
        o[O_TRACK] = track
        o[O_RATE] = rate
        o[O_AIR] = air
        o[O_REWARD] = track + rate + air
        o[O_X] = s[L.X]
        o[O_V] = s[L.V]
        o[O_REF] = ref
        o[O_ERR] = err
        o[O_FORCE] = f_true
        o[O_AIRKG] = air_kg
        o[O_P1] = s[L.P1]
        o[O_P2] = s[L.P2]
        o[O_I1] = currents[i, 0]
        o[O_I2] = currents[i, 1]
        o[O_FAULT] = s[L.FAULT]
