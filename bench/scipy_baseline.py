"""scipy ``solve_ivp`` on :class:`pymodel.PyModel`, stepped in control chunks like an env.

Each chunk (1 ms by default) is one ``solve_ivp`` call with constant inputs, as a
controller would drive it. The pipe delay: the delayed spool positions xs(t - L_t/c)
come from the dense output of the earlier chunks (L_t/c = 1.46 ms exceeds the chunk, so
the delayed time always lies in a finished chunk; before t = 0 the spools are closed,
as in the kernel's zeroed history). Hard stops and spool travel limits are terminal
events: at an event the rod (spool) is set onto the limit with its inward velocity
zeroed, as the kernel's inelastic impact and projection do, and the chunk continues.
"""

from __future__ import annotations

import bisect

import numpy as np
from scipy.integrate import solve_ivp

from bench.pymodel import PyModel
from pneumatic_gym import layout as L

# state scales for the absolute tolerance: atol = rtol * scale
SCALE = np.array([0.1, 1.0, 1e-5, 1e5, 1e5, 300.0, 300.0, 1e-3, 1.0, 1e-3, 1.0, 1e-5, 1e-5, 1e-5])


class ChunkedSolveIVP:
    def __init__(self, P, y0, method="LSODA", rtol=1e-3):
        self.m = PyModel(P)
        self.y = np.array(y0[: L.NY], dtype=float)
        self.t = 0.0
        self.method, self.rtol, self.atol = method, rtol, rtol * SCALE
        self.seg_t0: list[float] = []
        self.seg_sol: list = []
        self.n_rhs = 0
        half, xmax = self.m.half, P.spool_travel_m
        self.limits = [
            (L.X, L.V, -half, -1.0),
            (L.X, L.V, half, 1.0),
            (L.XS1, L.VS1, -xmax, -1.0),
            (L.XS1, L.VS1, xmax, 1.0),
            (L.XS2, L.VS2, -xmax, -1.0),
            (L.XS2, L.VS2, xmax, 1.0),
        ]
        self.events = []
        for ix, _, lim, d in self.limits:

            def ev(t, y, ix=ix, lim=lim):
                return y[ix] - lim

            ev.terminal, ev.direction = True, d  # solve_ivp reads these attributes of an event function
            self.events.append(ev)

    def _xs_delayed(self, t):
        s = t - self.m.delay_s
        if s < 0.0 or not self.seg_t0:
            return 0.0, 0.0
        k = max(bisect.bisect_right(self.seg_t0, s) - 1, 0)
        y = self.seg_sol[k](s)
        return y[L.XS1], y[L.XS2]

    def _fun(self, t, y):
        self.n_rhs += 1
        return self.m.rhs(y, self._xs_delayed(t))

    def advance(self, i1, i2, f_ext, dt, t_eval=None):
        """Integrate [t, t + dt] with constant inputs; returns samples at t_eval (or None)."""
        m = self.m
        m.i1, m.i2, m.f_ext = i1, i2, f_ext
        t_end = self.t + dt
        out_t, out_y = [], []
        events, n_ev = self.events, 0
        while self.t < t_end - 1e-15:
            te = None if t_eval is None else t_eval[(t_eval > self.t) & (t_eval <= t_end)]
            if te is not None and not len(te):
                te = None
            sol = solve_ivp(
                self._fun,
                (self.t, t_end),
                self.y,
                method=self.method,
                rtol=self.rtol,
                atol=self.atol,
                events=events,
                dense_output=True,
                t_eval=te,
            )
            if sol.status < 0:
                raise RuntimeError(sol.message)
            self.seg_t0.append(self.t)
            self.seg_sol.append(sol.sol)
            if len(self.seg_t0) > 64:  # keep a few ms: the delay looks back 1.5 ms only
                del self.seg_t0[:32], self.seg_sol[:32]
            if te is not None and len(sol.t):
                out_t.append(sol.t)
                out_y.append(np.asarray(sol.y).T)
            y = sol.y_events and next((ye[0] for ye in sol.y_events if len(ye)), None)
            if sol.status == 1 and y is not None:
                t_hit = next(tt[0] for tt in sol.t_events if len(tt))
                y = np.array(y)
                for k in range(len(self.events)):
                    if len(sol.t_events[k]):
                        ix, iv, lim, d = self.limits[k]
                        y[ix] = lim
                        if y[iv] * d > 0.0:
                            y[iv] = 0.0
                n_ev += 1
                if n_ev > 8 or t_hit <= self.t + 1e-12:  # chattering at a limit: finish the chunk without events
                    events = None
                self.t, self.y = float(t_hit), y
            else:
                self.t, self.y = t_end, sol.y[:, -1].copy()
        self.t = t_end
        if t_eval is None:
            return None
        tt = np.concatenate(out_t)
        yy = np.concatenate(out_y)
        _, idx = np.unique(tt, return_index=True)  # an event point can end one segment and start the next
        return tt[idx], yy[idx]


def run_scenario(kw, method, rtol, control_dt=1e-3, sample_dt=1e-4):
    """A paper scenario (kwargs of pneumatic_gym.simulate) in control chunks; samples every sample_dt."""
    from pneumatic_gym.state import initial_state

    P = kw["params"]
    y0 = initial_state(P, x0_m=kw.get("x0_m", 0.0), p1_pa=kw.get("p1_0_pa"), p2_pa=kw.get("p2_0_pa"))
    cur = kw["currents_a"]
    cur = cur if callable(cur) else (lambda t, c=tuple(cur): c)
    f = kw.get("f_ext_n", 0.0)
    f = f if callable(f) else (lambda t, f0=float(f): f0)
    n = int(round(kw["duration_s"] / control_dt))
    s = ChunkedSolveIVP(P, y0, method, rtol)
    ts, ys = [0.0], [y0[: L.NY].copy()]
    for k in range(n):
        t = k * control_dt
        i1, i2 = cur(t)
        te = t + sample_dt * np.arange(1, int(round(control_dt / sample_dt)) + 1)
        te[-1] = min(te[-1], t + control_dt)
        tt, yy = s.advance(float(i1), float(i2), float(f(t)), control_dt, t_eval=te)
        keep = np.isin(np.round(tt / sample_dt), np.round(te / sample_dt))
        ts.extend(tt[keep])
        ys.extend(yy[keep])
    return np.array(ts), np.array(ys), s.n_rhs
