"""The cascaded controller's per-step law as one numba kernel over a batch of envs.

Symbols (SI): x, v rod position [m] and speed [m/s]; p1, p2 chamber pressures [Pa];
F_p = p1 A1 - p2 A2 - p_atm A_r pneumatic force [N]; r reference [m] or [N]; i valve
currents [A]. The plant constants are the *nominal* plant's (the controller never sees
the randomized one). Three layers, outermost first:

1. task loop -> desired pneumatic force F_d [N]
   * position: a critically damped prefilter of the previewed reference gives (r_f, v_f,
     a_f); a_d = a_f + k_p e + k_v (v_f - v); F_d = M^ a_d + friction
     feedforward F_c^ tanh((v_f + e / t_fr) / v_eps) + b^ + k_i int e (the integral is a
     force, not mass-scaled, so a light rod still breaks away from stiction; so is the
     stiffness floor k_x e), with (M^, F_c^, b^) from
     recursive least squares on M a = F_p - sigma2 v - F_c tanh(v / v_eps) - b.
   * force: PI on the contact-force error around F_d = r + friction feedforward, with
     an approach phase until contact is measured: the position law on a ramp at v_app
     (``approach_push = 0``), or (``approach_push = 1``) a damped push F_d = r_f (1 - v / v_app)
     + friction + b^ + F_s, where the breakaway force F_s = k_i int (ramp - x) grows only until
     the rod has moved MOVE_M and is then held (the load that broke stiction), the RLS takes no
     data once a contact force shows (impact), and the load b^ + F_s is handed to the contact
     integrator at contact (bumpless).
2. force/pressure loop -> desired pressure rates: A1 p1' - A2 p2' = k_F (F_d - F_p) and
   p1' + p2' = k_S (2 p_m - p1 - p2) (the second valve sets the mean pressure p_m).
3. valve inversion per chamber: the energy equation gives the mass flow
   m' = (V p' + gamma p V') / (gamma R T); the orifice law (choked/subsonic, the
   simulator's own flow function) gives the port area; the circle-segment port curve
   (bisection) gives the spool opening, dead band included; the static spool balance
   2 k_s x_s = K_sol i gives the current, plus a lead t_lead di/dt for the spool lag.
"""

from __future__ import annotations

import math

import numpy as np

from pneumatic_gym.jit import njit
from pneumatic_gym.physics.orifice import flow_function, gas_constants
from pneumatic_gym.physics.valve import port_area

# measurement columns meas[n, :]
M_X, M_V, M_P1, M_P2, M_FORCE, M_REF = range(6)
M_PREVIEW = 6  # then the preview values in the order of ``offsets``
# controller state columns st[n, :]
(
    S_RF,
    S_VF,
    S_INT,
    S_VHAT,
    S_AHAT,
    S_FP1,
    S_FP2,
    S_VPREV,
    S_M,
    S_FC,
    S_B,
    S_I1,
    S_I2,
    S_CONTACT,
    S_FRESH,
    S_FC1,
    S_FC2,
    S_X0,
    S_MOVED,
    S_TOUCH,
    S_RPREV,
) = range(21)
S_P = 21  # then the 3 x 3 RLS covariance, row-major
NS = S_P + 9
# gains vector g[:]
(
    G_OMEGA,
    G_ZETA,
    G_KI,
    G_KF,
    G_LEAD,
    G_PREFILTER,
    G_FRIC,
    G_FRIC_T,
    G_PMEAN,
    G_KS,
    G_TLEAD,
    G_M0,
    G_FORGET,
    G_VEPS,
    G_TV,
    G_RAMP,
    G_FKP,
    G_FKI,
    G_VAPP,
    G_FKV,
    G_KX,
    G_FSCALE,
    G_PUSH,
    G_MFLOOR,
    G_JUMP_LEAD,
    G_KXD,
) = range(26)
NG = 26
# nominal plant constants c[:]
(
    C_A1,
    C_A2,
    C_AR,
    C_PATM,
    C_PSUP,
    C_TSUP,
    C_TAMB,
    C_V01,
    C_V02,
    C_STROKE,
    C_GAMMA,
    C_R,
    C_CDIN,
    C_CDEX,
    C_RH,
    C_PW,
    C_NP,
    C_KS,
    C_KSOL,
    C_IMAX,
    C_MP,
    C_FC,
    C_SIG2,
    C_DT,
    C_FORCE_TASK,
    C_BLAM,
) = range(26)
NC = 26
INT_BAND_M = 0.01  # position error below which the integral acts [m]
INT_MAX_N = 5.0  # bound of the integral force [N]: a few times the seal's static friction
MOVE_M = 1.0e-3  # force task, push approach: displacement that counts as broken away [m] (50x the noise)
REF_TOL = 1e-9  # relative change of the reference that counts as a change (float32 observations round at ~6e-8)
TOUCH_N = 0.25  # force task, push approach: contact force that ends the RLS's data [N] (5x the noise)


@njit
def _preview(meas, offsets, lead_steps):
    """Reference lead_steps ahead, piecewise linear through (0, r) and the preview nodes."""
    if lead_steps <= 0.0:
        return meas[M_REF]
    k0, r0 = 0.0, meas[M_REF]
    for j in range(offsets.shape[0]):
        k1, r1 = float(offsets[j]), meas[M_PREVIEW + j]
        if lead_steps <= k1:
            return r0 + (r1 - r0) * (lead_steps - k0) / (k1 - k0)
        k0, r0 = k1, r1
    return r0


@njit
def _target(m, s, offsets, lead_steps, jump_lead_steps):
    """The previewed target: ``_preview``, except that a *held* reference (unchanged since the
    last step) stays the target while the preview's first change lies beyond jump_lead_steps:
    a jump ahead then moves the rod only that early (the lead is there for moving references,
    whose phase lag it makes up). jump_lead_steps >= lead_steps: ``_preview`` itself."""
    if jump_lead_steps >= lead_steps or m[M_REF] != s[S_RPREV]:
        return _preview(m, offsets, lead_steps)
    for j in range(offsets.shape[0]):
        if abs(m[M_PREVIEW + j] - m[M_REF]) > REF_TOL * (1.0 + abs(m[M_REF])):
            if float(offsets[j]) <= jump_lead_steps:
                return _preview(m, offsets, lead_steps)
            return m[M_REF]
    return m[M_REF]


@njit
def _opening(area, r_h, p_w, n_p, ramp_area):
    """Spool opening |x_s| [m] that uncovers ``area`` [m^2]: bisection on the port curve.
    Below ramp_area the opening ramps linearly from 0 to the port edge (no chatter at 0)."""
    edge = p_w - r_h
    if area <= 0.0:
        return 0.0
    if area < ramp_area:
        return edge * area / ramp_area
    full = n_p * math.pi * r_h * r_h
    if area >= full:
        return p_w + r_h
    lo, hi = edge, p_w + r_h
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if port_area(mid, r_h, p_w, n_p) < area:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@njit
def _valve_current(mdot, p, c, gc, ramp_frac):
    """Current [A] that makes the chamber's valve pass mdot [kg/s] (+ into the chamber)."""
    gam, rgas = c[C_GAMMA], c[C_R]
    full = c[C_NP] * math.pi * c[C_RH] * c[C_RH]
    if mdot >= 0.0:
        pu, pd, t_u, cd = c[C_PSUP], p, c[C_TSUP], c[C_CDIN]
        sign = 1.0
    else:
        pu, pd, t_u, cd = p, c[C_PATM], c[C_TAMB], c[C_CDEX]
        sign = -1.0
    if pu <= pd:  # no flow possible that way: open fully toward it (nothing better to do)
        area = full
    else:
        phi, _ = flow_function(pd / pu, gc)
        flux = cd * pu * math.sqrt(gam / (rgas * t_u)) * phi  # kg/(s m^2) of geometric area
        area = abs(mdot) / max(flux, 1e-300)
    xs = _opening(area, c[C_RH], c[C_PW], c[C_NP], ramp_frac * full)
    return sign * 2.0 * c[C_KS] * xs / c[C_KSOL]


@njit
def _rls(st, phi0, phi1, phi2, y, lam):
    """One recursive-least-squares update of theta = (M, F_c, b) with forgetting lam."""
    p = st[S_P : S_P + 9]
    ph = (phi0, phi1, phi2)
    pp = np.empty(3)
    for a in range(3):
        pp[a] = p[3 * a] * ph[0] + p[3 * a + 1] * ph[1] + p[3 * a + 2] * ph[2]
    den = lam + ph[0] * pp[0] + ph[1] * pp[1] + ph[2] * pp[2]
    err = y - (st[S_M] * ph[0] + st[S_FC] * ph[1] + st[S_B] * ph[2])
    st[S_M] += pp[0] / den * err
    st[S_FC] += pp[1] / den * err
    st[S_B] += pp[2] / den * err
    tr = p[0] + p[4] + p[8]
    div = lam if tr < 1e3 else 1.0  # covariance wind-up guard
    for a in range(3):
        for b in range(3):
            p[3 * a + b] = (p[3 * a + b] - pp[a] * pp[b] / den) / div


@njit
def _force_law(s, m, g, offsets, x, vh, mass, fc, kp, kv, ki, veps, dt, f_max, f_min, push):
    """Force task: desired pneumatic force F_d [N] of the approach or the contact-force loop."""
    wr = g[G_PREFILTER]
    f_meas = m[M_FORCE]
    rt = _target(m, s, offsets, g[G_LEAD] / dt, g[G_JUMP_LEAD] / dt)
    s[S_RF] += dt * wr * (rt - s[S_RF])  # first-order prefilter of the force reference
    ef = s[S_RF] - f_meas
    if f_meas > 0.5 * rt and rt > 0.0 and s[S_CONTACT] == 0.0:
        s[S_CONTACT] = 1.0
        if push:  # the approach's load (bias + breakaway force) carries on in contact
            s[S_INT] = (s[S_B] + ki * s[S_INT]) / max(g[G_FKI], 1e-9)
        else:
            s[S_INT] = 0.0  # the approach's integral is a position integral
    if s[S_CONTACT] == 0.0 and push:  # approach: damped push, breakaway force until the rod moves
        if s[S_MOVED] == 0.0:
            s[S_VF] += g[G_VAPP] * dt
            s[S_INT] = min(max(s[S_INT] + (s[S_VF] - x) * dt, 0.0), INT_MAX_N / ki)
            if x - s[S_X0] > MOVE_M:
                s[S_MOVED] = 1.0
        fd = s[S_RF] * (1.0 - vh / g[G_VAPP]) + g[G_FRIC] * fc + s[S_B] + ki * s[S_INT]
    elif s[S_CONTACT] == 0.0:  # approach: track a position ramp toward the environment at v_app
        s[S_VF] += g[G_VAPP] * dt
        e = s[S_VF] - x
        fd = (
            mass * (kp * e + kv * (g[G_VAPP] - vh))
            + g[G_KX] * e
            + ki * s[S_INT]
            + g[G_FRIC] * fc * math.tanh((g[G_VAPP] + e / g[G_FRIC_T]) / veps)
            + s[S_B]
        )
        s[S_INT] = min(max(s[S_INT] + e * dt, -INT_MAX_N / ki), INT_MAX_N / ki)
    else:
        fd = (
            s[S_RF]
            + g[G_FKP] * ef
            + g[G_FKI] * s[S_INT]
            + g[G_FRIC] * fc * math.tanh(ef / g[G_FSCALE])
            - mass * g[G_FKV] * vh
        )
        sat = (fd > f_max and ef > 0.0) or (fd < f_min and ef < 0.0)
        if not sat:
            s[S_INT] += ef * dt
    return fd


@njit
def cascade_step(meas, start, st, g, c, offsets, actions):
    """Actions[n, 2] in [-1, 1] from measurements meas[n, :] (SI); st[n, NS] is updated.
    start[n] != 0 resets that env's controller state from its current measurement."""
    gc = gas_constants(c[C_GAMMA], c[C_BLAM])
    dt = c[C_DT]
    a1, a2, ar = c[C_A1], c[C_A2], c[C_AR]
    force_task = c[C_FORCE_TASK] > 0.0
    w = g[G_OMEGA]
    kp, kv, ki = w * w, 2.0 * g[G_ZETA] * w, g[G_KI]
    wr = g[G_PREFILTER]
    veps = g[G_VEPS]
    f_max = c[C_PSUP] * a1 - c[C_PATM] * a2 - c[C_PATM] * ar
    f_min = c[C_PATM] * a1 - c[C_PSUP] * a2 - c[C_PATM] * ar
    av = dt / (g[G_TV] + dt)  # first-order filter coefficient of the velocity/force filters
    for i in range(meas.shape[0]):
        s = st[i]
        m = meas[i]
        x, v, p1, p2 = m[M_X], m[M_V], m[M_P1], m[M_P2]
        fp = p1 * a1 - p2 * a2 - c[C_PATM] * ar
        if start[i] != 0 or s[S_FRESH] == 0.0:
            s[:] = 0.0
            s[S_RF] = m[M_FORCE] if force_task else x
            s[S_VF] = x if force_task else 0.0  # force task: the approach ramp's position
            s[S_X0] = x
            s[S_VHAT] = v
            s[S_VPREV] = v
            s[S_FP1] = fp
            s[S_FP2] = fp
            s[S_FC1] = s[S_FC2] = m[M_FORCE]
            s[S_RPREV] = m[M_REF]
            s[S_M] = g[G_M0]
            s[S_FC] = c[C_FC]
            for a in range(3):
                s[S_P + 4 * a] = (1.0, 4.0, 4.0)[a]
            s[S_FRESH] = 1.0
        # filtered speed, acceleration and (matching lag) pneumatic force for the RLS
        vh = s[S_VHAT] + av * (v - s[S_VHAT])
        ah = s[S_AHAT] + av * ((vh - s[S_VPREV]) / dt - s[S_AHAT])
        s[S_FP1] += av * (fp - s[S_FP1])
        s[S_FP2] += av * (s[S_FP1] - s[S_FP2])
        s[S_FC1] += av * (m[M_FORCE] - s[S_FC1])  # contact force through the same filter
        s[S_FC2] += av * (s[S_FC1] - s[S_FC2])
        s[S_VPREV], s[S_VHAT], s[S_AHAT] = vh, vh, ah
        push = force_task and g[G_PUSH] > 0.0
        if push and max(m[M_FORCE], s[S_FC2]) > TOUCH_N:
            s[S_TOUCH] = 1.0  # impact: accelerations and the lagged contact force do not fit the model
        if abs(vh) > 4.0 * veps and s[S_TOUCH] == 0.0:  # sliding: the friction model holds, the data are informative
            # the measured contact force (force task) is a known load, not part of the bias
            y = s[S_FP2] - c[C_SIG2] * vh - (s[S_FC2] if force_task else 0.0)
            _rls(s, ah, math.tanh(vh / veps), 1.0, y, g[G_FORGET])
        mass = min(max(s[S_M], g[G_MFLOOR] * c[C_MP]), c[C_MP] + 5.0)  # the moving mass is M_p + M_l >= M_p
        fc = min(max(s[S_FC], 0.0), 3.0 * c[C_FC])
        if not force_task:
            rt = _target(m, s, offsets, g[G_LEAD] / dt, g[G_JUMP_LEAD] / dt)
            af = wr * wr * (rt - s[S_RF]) - 2.0 * wr * s[S_VF]
            s[S_VF] += af * dt
            s[S_RF] += s[S_VF] * dt
            e = s[S_RF] - x
            # damping for the whole stiffness M k_p + d k_x (k_x is not mass-scaled: on a light
            # rod it dominates, and k_v = 2 zeta w alone leaves the loop underdamped)
            kvi = kv if g[G_KXD] == 0.0 else 2.0 * g[G_ZETA] * math.sqrt(kp + g[G_KXD] * g[G_KX] / mass)
            ad = af + kp * e + kvi * (s[S_VF] - vh)
            fd = (
                mass * ad
                + g[G_KX] * e
                + ki * s[S_INT]
                + g[G_FRIC] * fc * math.tanh((s[S_VF] + e / g[G_FRIC_T]) / veps)
                + s[S_B]
            )
            sat = (fd > f_max and e > 0.0) or (fd < f_min and e < 0.0)
            if not sat and abs(e) < INT_BAND_M:  # integrate near the target only: no wind-up in transients
                s[S_INT] = min(max(s[S_INT] + e * dt, -INT_MAX_N / ki), INT_MAX_N / ki)
        else:
            fd = _force_law(s, m, g, offsets, x, vh, mass, fc, kp, kv, ki, veps, dt, f_max, f_min, push)
        s[S_RPREV] = m[M_REF]
        fd = min(max(fd, f_min), f_max)
        # force and mean-pressure loop -> pressure rates
        fdot = g[G_KF] * (fd - fp)
        pm = c[C_PATM] + g[G_PMEAN] * (c[C_PSUP] - c[C_PATM])
        sig = g[G_KS] * (2.0 * pm - p1 - p2)
        pd1 = (fdot + a2 * sig) / (a1 + a2)
        pd2 = (a1 * sig - fdot) / (a1 + a2)
        half = 0.5 * c[C_STROKE]
        xc = min(max(x, -half), half)
        v1 = c[C_V01] + a1 * (xc + half)
        v2 = c[C_V02] + a2 * (half - xc)
        grt = c[C_GAMMA] * c[C_R] * c[C_TSUP]
        md1 = (v1 * pd1 + c[C_GAMMA] * p1 * a1 * vh) / grt
        md2 = (v2 * pd2 - c[C_GAMMA] * p2 * a2 * vh) / grt
        i1 = _valve_current(md1, p1, c, gc, g[G_RAMP])
        i2 = _valve_current(md2, p2, c, gc, g[G_RAMP])
        lead = g[G_TLEAD] / dt
        if start[i] != 0:
            s[S_I1], s[S_I2] = i1, i2
        u1 = i1 + lead * (i1 - s[S_I1])
        u2 = i2 + lead * (i2 - s[S_I2])
        s[S_I1], s[S_I2] = i1, i2
        actions[i, 0] = min(max(u1 / c[C_IMAX], -1.0), 1.0)
        actions[i, 1] = min(max(u2 / c[C_IMAX], -1.0), 1.0)
