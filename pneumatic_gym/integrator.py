"""Fixed-step integrator: one numba call advances one control interval (all substeps).

Scheme: the two-stage Rosenbrock W-method ROS2 (Verwer et al. 1999, gamma = 1 + 1/sqrt 2)
with the diagonal Jacobian estimate of :func:`physics.model.rhs`. A W-method keeps
second order for *any* Jacobian estimate, and the diagonal terms make the stiff
self-couplings (LuGre bristle relaxation at sigma0 |v| / g ~ 1e5 1/s, orifice
conductances of small chambers, inflow mixing) L-stable, so the step is set by accuracy,
not stability: two right-hand-side evaluations per step. After each step the rod is
projected onto its stroke (inelastic stop) and the spools onto their travel.

The pipe delays the valve's opening by L_t/c: each actuator carries a ring buffer
``hist[H, NHIST]`` of spool positions, one row per step, read with linear interpolation;
within the current step (delays shorter than a stage offset) the spool is interpolated
towards the stage's own value, so a vanishing delay tends continuously to no pipe, and
length 0 bypasses the pipe exactly.
"""
from __future__ import annotations

import math

import numpy as np
from numba import prange

from . import layout as L
from ._jit import njit, njit_parallel
from .physics.model import rhs
from .physics.orifice import gas_constants
from .physics.pipe import delay

GAMMA_W = 1.0 + 1.0 / math.sqrt(2.0)


def history_length(delay_s: float, h_s: float) -> int:
    """Ring-buffer length [samples] that holds a delay of delay_s at step h_s."""
    return int(math.ceil(delay_s / h_s)) + 3


@njit
def _lookup(hist, head, back, y_stage, stage_frac, out):
    """Spool positions ``back`` steps (fractional) before row ``head`` (time t_n). A
    negative ``back`` falls between t_n and the stage state ``y_stage`` at t_n + stage_frac h."""
    n = hist.shape[0]
    if back <= 0.0:  # delay shorter than the stage offset
        s = -back / stage_frac if stage_frac > 0.0 else 1.0
        out[L.H_XS1] = (1.0 - s) * hist[head, L.H_XS1] + s * y_stage[L.XS1]
        out[L.H_XS2] = (1.0 - s) * hist[head, L.H_XS2] + s * y_stage[L.XS2]
        return
    j = int(back)
    frac = back - j
    if j + 1 >= n:  # buffer too short: cannot happen when sized by history_length
        j = n - 2
        frac = 1.0
    i0 = (head - j) % n
    i1 = (head - j - 1) % n
    for k in range(L.NHIST):
        out[k] = (1.0 - frac) * hist[i0, k] + frac * hist[i1, k]


@njit
def _project(y, prm):
    """Inelastic hard stops for the rod, travel limits for the spools."""
    half = 0.5 * prm[L.K_STROKE]
    if y[L.X] <= -half:
        y[L.X] = -half
        if y[L.V] < 0.0:
            y[L.V] = 0.0
    elif y[L.X] >= half:
        y[L.X] = half
        if y[L.V] > 0.0:
            y[L.V] = 0.0
    xs_max = prm[L.K_XSMAX]
    for ix, iv in ((L.XS1, L.VS1), (L.XS2, L.VS2)):
        if y[ix] >= xs_max:
            y[ix] = xs_max
            if y[iv] > 0.0:
                y[iv] = 0.0
        elif y[ix] <= -xs_max:
            y[ix] = -xs_max
            if y[iv] < 0.0:
                y[iv] = 0.0


@njit
def _healthy(y) -> float:
    for k in range(L.NY):
        if not math.isfinite(y[k]):
            return L.FAULT_NONFINITE
    if y[L.P1] <= 0.0 or y[L.P2] <= 0.0 or y[L.T1] <= 0.0 or y[L.T2] <= 0.0:
        return L.FAULT_PRESSURE
    return L.FAULT_NONE


@njit
def _ros2(y, f0, jac, prm, gc, i1, i2, f_ext, h, frac, hist, head, back_b, piped, k1, f1, jtmp, y1, dl, aux, yn):
    """One ROS2 step of size h from y into yn, given f0 = f(y) and the Jacobian estimate
    jac at y (both read only); h = frac * h_grid; the stage-2 spool delay is ``back_b``
    rows before ``head``."""
    for k in range(L.NY):
        k1[k] = f0[k] / (1.0 - GAMMA_W * h * jac[k])
        y1[k] = y[k] + h * k1[k]
    if piped:
        _lookup(hist, head, back_b, y1, frac, dl)
    rhs(y1, prm, gc, i1, i2, f_ext, dl, piped, f1, jtmp, aux)
    for k in range(L.NY):
        k2 = (f1[k] - 2.0 * k1[k]) / (1.0 - GAMMA_W * h * jac[k])
        yn[k] = y[k] + h * (1.5 * k1[k] + 0.5 * k2)


@njit
def advance(state, hist, prm, i1, i2, f_ext, h, n_sub, diag):
    """Advance one actuator by n_sub steps of h [s] with constant currents i1, i2 [A] and
    external force f_ext [N]; updates state[NS] and hist[H, NHIST] in place and writes
    diag[ND] at the final state. A faulted state is left untouched.

    A step in which the rod reaches a stop is redone as two partial steps that meet exactly
    at the impact, so the impact time is not rounded to the step (a first-order error).
    """
    if state[L.FAULT] != 0.0:
        return
    y = state[: L.NY]
    ws = np.empty((10, L.NY))  # one allocation for all stage vectors
    f0, jac, fm, jm, k1, f1, jtmp, y1, yn, ym = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5], ws[6], ws[7], ws[8], ws[9]
    aux = np.empty(L.ND)
    dl = np.zeros(L.NHIST)
    gc = gas_constants(prm[L.K_GAMMA], prm[L.K_BLAM])
    n_hist = hist.shape[0]
    tau = delay(prm[L.K_LT], prm[L.K_R], prm[L.K_GAMMA], prm[L.K_TSUP])
    piped = prm[L.K_LT] > 0.0
    back = tau / h  # steps between a stage time and its delayed time
    half = 0.5 * prm[L.K_STROKE]
    head = int(state[L.HEAD])
    for _ in range(n_sub):
        # store the spool positions of t_n; a stage at t_n + s h looks back - s rows
        head = (head + 1) % n_hist
        hist[head, L.H_XS1] = y[L.XS1]
        hist[head, L.H_XS2] = y[L.XS2]
        if piped:
            _lookup(hist, head, back, y, 1.0, dl)
        rhs(y, prm, gc, i1, i2, f_ext, dl, piped, f0, jac, aux)
        _ros2(y, f0, jac, prm, gc, i1, i2, f_ext, h, 1.0, hist, head, back - 1.0, piped, k1, f1, jtmp, y1, dl, aux, yn)
        x0 = y[L.X]
        x1 = yn[L.X]
        stop = 0.0
        if x1 < -half < x0:
            stop = -half
        elif x0 < half < x1:
            stop = half
        if stop != 0.0:
            theta = min(max((stop - x0) / (x1 - x0), 1e-3), 1.0)
            _ros2(y, f0, jac, prm, gc, i1, i2, f_ext, theta * h, theta, hist, head, back - theta, piped, k1, f1, jtmp, y1, dl, aux, ym)
            ym[L.X] = stop  # inelastic impact exactly at the stop
            if (stop < 0.0 and ym[L.V] < 0.0) or (stop > 0.0 and ym[L.V] > 0.0):
                ym[L.V] = 0.0
            if theta < 1.0:
                # the remainder starts at t_n + theta h; its stage 2 is at t_n + h
                if piped:
                    _lookup(hist, head, back - theta, ym, theta, dl)
                rhs(ym, prm, gc, i1, i2, f_ext, dl, piped, fm, jm, aux)
                _ros2(ym, fm, jm, prm, gc, i1, i2, f_ext, (1.0 - theta) * h, 1.0, hist, head, back - 1.0, piped, k1, f1, jtmp, y1, dl, aux, yn)
            else:
                yn[:] = ym
        _project(yn, prm)
        fault = _healthy(yn)
        if fault != 0.0:
            state[L.FAULT] = fault
            break
        y[:] = yn
    state[L.HEAD] = head
    # diagnostics at the final time t_N = t_head + h
    if piped:
        _lookup(hist, head, back - 1.0, y, 1.0, dl)
    rhs(y, prm, gc, i1, i2, f_ext, dl, piped, f0, jac, aux, True)
    for k in range(L.ND):
        diag[k] = aux[k]


@njit
def advance_batch_serial(states, hists, prms, currents, f_ext, h, n_sub, diags):
    """:func:`advance` for N actuators in one call, serially (small N, busy machines)."""
    for i in range(states.shape[0]):
        advance(states[i], hists[i], prms[i], currents[i, 0], currents[i, 1], f_ext[i], h, n_sub, diags[i])


@njit_parallel
def advance_batch_parallel(states, hists, prms, currents, f_ext, h, n_sub, diags):
    """:func:`advance` for N actuators in one call, parallel over cores (``prange``)."""
    for i in prange(states.shape[0]):
        advance(states[i], hists[i], prms[i], currents[i, 0], currents[i, 1], f_ext[i], h, n_sub, diags[i])


PARALLEL_MIN_BATCH = 32
"""Below this batch size the serial kernel is used: a parallel launch costs more than it saves."""


def advance_batch(states, hists, prms, currents, f_ext, h, n_sub, diags, parallel=None):
    """Dispatch to the serial or parallel batch kernel (``parallel=None``: by batch size)."""
    if parallel is None:
        parallel = states.shape[0] >= PARALLEL_MIN_BATCH
    fn = advance_batch_parallel if parallel else advance_batch_serial
    fn(states, hists, prms, currents, f_ext, float(h), int(n_sub), diags)
