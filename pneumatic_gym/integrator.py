"""Fixed-step integrator: one numba call advances one control interval (all substeps).

Scheme: the two-stage Rosenbrock W-method ROS2 (Verwer et al. 1999, gamma = 1 + 1/sqrt 2)
with the diagonal Jacobian estimate of :func:`physics.model.rhs`. A W-method keeps
second order for *any* Jacobian estimate, and the diagonal terms make the stiff
self-couplings (LuGre bristle relaxation at sigma0 |v| / g ~ 1e5 1/s, orifice
conductances of small chambers, inflow mixing) L-stable, so the step is set by accuracy,
not stability: two right-hand-side evaluations per step. After each step the rod is
projected onto its stroke (inelastic stop) and the spools onto their travel.

The pipe delay needs the valve flows of the past: each actuator carries a ring buffer
``hist[H, NHIST]`` of port flows, one sample per step, read with linear interpolation.
Delays shorter than the stage offset use the newest sample (an O(h) approximation only
for pipes shorter than about c h ~ 2 cm); length 0 bypasses the pipe exactly.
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
def _lookup(hist, head, back, out):
    """Port flows ``back`` steps (fractional, >= 0 after clamping) before sample ``head``."""
    n = hist.shape[0]
    if back < 0.0:
        back = 0.0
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
def _ros2(y, f0, jac, prm, gc, i1, i2, f_ext, h, dl_b, piped, k1, f1, jtmp, y1, aux, yn):
    """One ROS2 step of size h from y into yn, given f0 = f(y) and the Jacobian estimate
    jac at y (both read only); dl_b: delayed port flows at the stage-2 time."""
    for k in range(L.NY):
        k1[k] = f0[k] / (1.0 - GAMMA_W * h * jac[k])
        y1[k] = y[k] + h * k1[k]
    rhs(y1, prm, gc, i1, i2, f_ext, dl_b, piped, f1, jtmp, aux)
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
    wa = np.empty((2, L.ND + L.NHIST))
    aux, aux2 = wa[0], wa[1]
    wd = np.zeros((2, L.NHIST))
    dl_a, dl_b = wd[0], wd[1]
    gc = gas_constants(prm[L.K_GAMMA], prm[L.K_BLAM])
    n_hist = hist.shape[0]
    tau = delay(prm[L.K_LT], prm[L.K_R], prm[L.K_GAMMA], prm[L.K_TSUP])
    piped = prm[L.K_LT] > 0.0
    back = tau / h  # steps between a stage time and its delayed time
    half = 0.5 * prm[L.K_STROKE]
    head = int(state[L.HEAD])
    for _ in range(n_sub):
        # head holds t_{n-1}: stage 1 (t_n) looks back - 1 samples before it. After the
        # push head holds t_n, and a stage at t_n + s h looks back - s samples before it.
        if piped:
            _lookup(hist, head, back - 1.0, dl_a)
        rhs(y, prm, gc, i1, i2, f_ext, dl_a, piped, f0, jac, aux)
        head = (head + 1) % n_hist
        for k in range(L.NHIST):
            hist[head, k] = aux[L.ND + k]
        if piped:
            _lookup(hist, head, back - 1.0, dl_b)
        _ros2(y, f0, jac, prm, gc, i1, i2, f_ext, h, dl_b, piped, k1, f1, jtmp, y1, aux2, yn)
        x0 = y[L.X]
        x1 = yn[L.X]
        stop = 0.0
        if x1 < -half < x0:
            stop = -half
        elif x0 < half < x1:
            stop = half
        if stop != 0.0:
            theta = min(max((stop - x0) / (x1 - x0), 1e-3), 1.0)
            if piped:
                _lookup(hist, head, back - theta, dl_b)
            _ros2(y, f0, jac, prm, gc, i1, i2, f_ext, theta * h, dl_b, piped, k1, f1, jtmp, y1, aux2, ym)
            ym[L.X] = stop  # inelastic impact exactly at the stop
            if (stop < 0.0 and ym[L.V] < 0.0) or (stop > 0.0 and ym[L.V] > 0.0):
                ym[L.V] = 0.0
            if theta < 1.0:
                if piped:
                    _lookup(hist, head, back - theta, dl_a)
                    _lookup(hist, head, back - 1.0, dl_b)
                rhs(ym, prm, gc, i1, i2, f_ext, dl_a, piped, fm, jm, aux2)
                _ros2(ym, fm, jm, prm, gc, i1, i2, f_ext, (1.0 - theta) * h, dl_b, piped, k1, f1, jtmp, y1, aux2, yn)
            else:
                yn[:] = ym
        _project(yn, prm)
        fault = _healthy(yn)
        if fault != 0.0:
            state[L.FAULT] = fault
            break
        y[:] = yn
    state[L.HEAD] = head
    if piped:
        _lookup(hist, head, back - 1.0, dl_a)
    rhs(y, prm, gc, i1, i2, f_ext, dl_a, piped, f0, jac, aux)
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
