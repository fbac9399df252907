"""Speed anchor at equal accuracy: our fixed-step kernel against SUNDIALS CVODE on the same,
compiled, equations.

The headline ratio of docs/performance.md (about 300x ``solve_ivp``) is against a right-hand
side in plain Python. Here CVODE (BDF, dense direct solver, finite-difference Jacobian;
scikit-sundae's binding of SUNDIALS) integrates the numba kernel itself,
:func:`pneumatic_gym.physics.model.rhs`, behind one compiled wrapper that also reads the pipe
delay; each right-hand side evaluation costs CVODE one Python-to-numba call. Both integrators
are stepped in 1 ms control intervals like an env: ours one :func:`advance` of 10 steps of
100 us; CVODE one ``solve`` per interval, re-initialised (an env's inputs may change at every
interval), the spool positions recorded every ``REC_S`` for the delay L_t / c = 2.9 ms (longer
than an interval, so it always reads a finished one; linear interpolation), rod stops and spool
travel limits as terminal events with the kernel's inelastic reset.

Equal accuracy: both against one converged reference (our integrator at 2.5 us, checked against
1.25 us) on the paper's runs (a)-(d), (g)-(h) of 0.3 s, sampled at the 1 ms interval ends: the
max rod-position error [mm] and max chamber-pressure error [% p_sup]. CVODE's tolerance is the
loosest of a scan (rtol, atol = rtol x the state scales) whose two errors are both at most
ours; that run and ours are then timed in the same process, interleaved, best of ``--reps``.

scikit-sundae is not a project dependency; run it from a side environment:

    python3 -m venv .anchor-venv && .anchor-venv/bin/pip install numpy numba scipy gymnasium scikit-sundae
    .anchor-venv/bin/pip install -e . --no-deps
    .anchor-venv/bin/python -m bench.anchor_cvode [--reps 3]
"""

from __future__ import annotations

import json
import os
import time
import warnings
from dataclasses import dataclass

import numpy as np

import pneumatic_gym as pg
from bench.bench_simulator import machine
from pneumatic_gym import layout as L
from pneumatic_gym.integrator import DEFAULT_DT_S, advance
from pneumatic_gym.jit import njit
from pneumatic_gym.physics.model import rhs
from pneumatic_gym.physics.orifice import gas_constants
from pneumatic_gym.state import empty_history, initial_state

CTRL_S = 1e-3
REC_S = 5e-5  # 20 records per interval: finer changes the errors by < 0.01 mm / 0.04 % p_sup, costs CVODE output stops
KEYS = "abcdgh"
RTOLS = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 5e-6, 3e-6, 2e-6, 1e-6, 7e-7, 5e-7, 3e-7, 2e-7, 1e-7)
# state scales for the absolute tolerance (x, v, z, p1, p2, T1, T2, xs1, vs1, xs2, vs2, m1, m2, m_air)
SCALE = np.array([0.1, 1.0, 1e-5, 1e5, 1e5, 300.0, 300.0, 1e-3, 1.0, 1e-3, 1.0, 1e-5, 1e-5, 1e-5])


@njit
def _rhs_delayed(t, y, yp, prm, gc, u, rec, rec_s, delay, x_off, piped, work):
    """f(t, y) into yp, with the spools of t - delay from ``rec`` (rows (xs1, xs2) every rec_s from t = 0)."""
    s = t - delay
    xsd = work[0, : L.NHIST]
    if s <= 0.0:  # before t = 0 the spools rest, as in the kernel's history
        xsd[L.H_XS1] = x_off
        xsd[L.H_XS2] = x_off
    else:
        q = s / rec_s
        j = min(int(q), rec.shape[0] - 2)
        f = q - j
        xsd[L.H_XS1] = (1.0 - f) * rec[j, 0] + f * rec[j + 1, 0]
        xsd[L.H_XS2] = (1.0 - f) * rec[j, 1] + f * rec[j + 1, 1]
    rhs(y, prm, gc, u[0], u[1], u[2], xsd, piped, yp, work[1, : L.NY + 2], work[2, : L.ND])


@njit
def _events(y, ev, idx, lim, sgn):
    for k in range(ev.shape[0]):
        ev[k] = sgn[k] * (lim[k] - y[idx[k]])  # > 0 inside, crosses 0 going out


class CvodeRun:
    """One actuator under CVODE, stepped in control intervals."""

    def __init__(self, params, y0, rtol, duration_s, rec_s=None):
        from sksundae.cvode import CVODE

        self.prm = params.pack()
        self.gc = gas_constants(params.heat_capacity_ratio, params.laminar_pressure_ratio)
        self.delay, self.x_off, self.piped = params.pipe_delay_s, params.spool_offset_m, params.tube_length_m > 0.0
        if self.piped and self.delay < CTRL_S:
            raise ValueError("the delay must exceed the control interval (it reads finished intervals)")
        self.u = np.zeros(3)
        self.work = np.zeros((3, 16))
        self.rec_s = REC_S if rec_s is None else rec_s
        self.rec = np.zeros((int(round(duration_s / self.rec_s)) + 2, 2))
        self.y = np.array(y0[: L.NY], dtype=float)
        self.t = 0.0
        half, xmax = 0.5 * params.stroke_m, params.spool_travel_m
        # (index, velocity index, limit, sign of the outward direction)
        self.limits = [(L.X, L.V, -half, -1.0), (L.X, L.V, half, 1.0)]
        self.limits += [(ix, iv, s * xmax, s) for ix, iv in ((L.XS1, L.VS1), (L.XS2, L.VS2)) for s in (-1.0, 1.0)]

        idx = np.array([lim[0] for lim in self.limits])
        lims = np.array([lim[2] for lim in self.limits])
        sgn = np.array([lim[3] for lim in self.limits])

        def events(t, y, ev):
            _events(y, ev, idx, lims, sgn)

        events.terminal = [True] * len(self.limits)
        events.direction = [-1] * len(self.limits)
        opts = dict(method="BDF", rtol=rtol, atol=rtol * SCALE, max_num_steps=100000, num_events=len(self.limits))
        self.solver = CVODE(self._f, eventsfn=events, **opts)
        self.solver_free = CVODE(self._f, **{k: v for k, v in opts.items() if k != "num_events"})
        self.nfev = 0

    def _f(self, t, y, yp):
        _rhs_delayed(
            t, y, yp, self.prm, self.gc, self.u, self.rec, self.rec_s, self.delay, self.x_off, self.piped, self.work
        )

    def advance(self, i1, i2, f_ext):
        """One control interval with constant inputs; records the spools at the self.rec_s grid."""
        self.u[:] = (i1, i2, f_ext)
        t_end = self.t + CTRL_S
        k0 = int(round(self.t / self.rec_s))
        grid = (k0 + np.arange(int(round(CTRL_S / self.rec_s)) + 1)) * self.rec_s
        self.rec[k0] = self.y[L.XS1], self.y[L.XS2]
        solver, n_ev = self.solver, 0
        while True:
            ts = grid[grid > self.t + 1e-15]
            res = solver.solve(np.concatenate([[self.t], ts]), self.y)
            if not res.success:
                raise RuntimeError(res.message)
            self.nfev += res.nfev
            got = res.t[1:]
            idx = np.round(got / self.rec_s).astype(int)
            on_grid = np.abs(idx * self.rec_s - got) < 1e-12
            self.rec[idx[on_grid]] = res.y[1:][on_grid][:, [L.XS1, L.XS2]]
            self.t, self.y = float(res.t[-1]), res.y[-1].copy()
            if self.t >= t_end - 1e-15:
                break
            # a terminal event: onto the limit, inward velocity zeroed (the kernel's inelastic reset)
            for ix, iv, lim, s in self.limits:
                if s * (self.y[ix] - lim) >= -1e-12 * max(abs(lim), 1e-9):
                    self.y[ix] = lim
                    if self.y[iv] * s > 0.0:
                        self.y[iv] = 0.0
            n_ev += 1
            if n_ev > 8:  # chattering at a limit: finish the interval without events
                solver = self.solver_free
        self.t = t_end


def run_cvode(kw, rtol, rec_s=None):
    p = kw["params"]
    y0 = initial_state(p, x0_m=kw.get("x0_m", 0.0), p1_pa=kw.get("p1_0_pa"), p2_pa=kw.get("p2_0_pa"))
    n = int(round(kw["duration_s"] / CTRL_S))
    s = CvodeRun(p, y0, rtol, kw["duration_s"], rec_s)
    out = np.zeros((n + 1, 3))
    out[0] = y0[[L.X, L.P1, L.P2]]
    cur, force = _inputs(kw)
    for k in range(n):
        i1, i2 = cur(k * CTRL_S)
        s.advance(float(i1), float(i2), float(force(k * CTRL_S)))
        out[k + 1] = s.y[[L.X, L.P1, L.P2]]
    return out, s.nfev


def run_ours(kw, h=DEFAULT_DT_S):
    p = kw["params"]
    state = initial_state(p, x0_m=kw.get("x0_m", 0.0), p1_pa=kw.get("p1_0_pa"), p2_pa=kw.get("p2_0_pa"))
    hist, diag, prm = empty_history(p, h), np.zeros(L.ND), p.pack()
    n, n_sub = int(round(kw["duration_s"] / CTRL_S)), int(round(CTRL_S / h))
    out = np.zeros((n + 1, 3))
    out[0] = state[[L.X, L.P1, L.P2]]
    cur, force = _inputs(kw)
    for k in range(n):
        i1, i2 = cur(k * CTRL_S)
        advance(state, hist, prm, float(i1), float(i2), float(force(k * CTRL_S)), h, n_sub, diag)
        out[k + 1] = state[[L.X, L.P1, L.P2]]
    return out


def _inputs(kw):
    cur = kw["currents_a"]
    cur = cur if callable(cur) else (lambda t, c=tuple(cur): c)
    f = kw.get("f_ext_n", 0.0)
    return cur, (f if callable(f) else (lambda t, f0=float(f): f0))


def errors(out, ref, p_sup):
    return 1e3 * np.max(np.abs(out[:, 0] - ref[:, 0])), 100 * np.max(np.abs(out[:, 1:] - ref[:, 1:])) / p_sup


def worst(per_run):
    return max(e[0] for e in per_run), max(e[1] for e in per_run)


@dataclass
class Args:
    """SUNDIALS CVODE on the compiled right-hand side against our stepper, at equal accuracy."""

    reps: int = 3
    """repeats of each timing (the best counts)"""
    out: str = "results/bench"
    """output folder of the JSON record"""


def main(argv: list[str] | None = None) -> int:
    from pneumatic_gym import cli
    from pneumatic_gym.atomic import atomic_write_text

    args = cli.parse(Args, argv, description=__doc__, prog="python -m bench.anchor_cvode")
    warnings.simplefilter("ignore", category=UserWarning)  # the paper preset's passivity note
    runs = {k: kw for k, kw in pg.paper_scenarios().items() if k in KEYS}
    p_sup = pg.ActuatorParams.paper().supply_pressure_pa
    sim_s = sum(kw["duration_s"] for kw in runs.values())
    ref, ref_check = {}, []
    for k, kw in runs.items():
        r = pg.simulate(**kw, dt_s=2.5e-6, sample_dt_s=CTRL_S, accuracy="ignore")
        r2 = pg.simulate(**kw, dt_s=1.25e-6, sample_dt_s=CTRL_S, accuracy="ignore")
        ref[k] = np.column_stack([r2.x, r2.p1, r2.p2])
        ref_check.append(errors(np.column_stack([r.x, r.p1, r.p2]), ref[k], p_sup))
    ours_err = worst([errors(run_ours(kw), ref[k], p_sup) for k, kw in runs.items()])
    scan = []
    for rtol in RTOLS:
        try:
            res = {k: run_cvode(kw, rtol) for k, kw in runs.items()}
        except RuntimeError as exc:
            scan.append(dict(rtol=rtol, failed=str(exc)))
            continue
        e = worst([errors(out, ref[k], p_sup) for k, (out, _) in res.items()])
        scan.append(dict(rtol=rtol, x_mm=e[0], p_pct=e[1], nfev=sum(n for _, n in res.values())))
    match = next((s for s in scan if "x_mm" in s and s["x_mm"] <= ours_err[0] and s["p_pct"] <= ours_err[1]), None)
    t_ours, t_cvode = float("inf"), float("inf")
    for _ in range(args.reps):
        t0 = time.perf_counter()
        for kw in runs.values():
            run_ours(kw)
        t_ours = min(t_ours, time.perf_counter() - t0)
        if match is not None:
            t0 = time.perf_counter()
            for kw in runs.values():
                run_cvode(kw, match["rtol"])
            t_cvode = min(t_cvode, time.perf_counter() - t0)
    m = machine()
    print(
        f"{m['cpu']}, {m['cores']} cores, load {os.getloadavg()[0]:.2f}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"
    )
    print(f"reference check (2.5 us vs 1.25 us): {worst(ref_check)[0]:.4f} mm, {worst(ref_check)[1]:.4f} % p_sup\n")
    print("| CVODE rtol | max x error [mm] | max p error [% p_sup] | rhs evaluations |")
    print("|---:|---:|---:|---:|")
    for s in scan:
        if "failed" in s:
            print(f"| {s['rtol']:g} | failed: {s['failed']} | | |")
        else:
            print(f"| {s['rtol']:g} | {s['x_mm']:.3f} | {s['p_pct']:.3f} | {s['nfev']} |")
    print(f"\nours (100 us): {ours_err[0]:.3f} mm, {ours_err[1]:.3f} % p_sup")
    out = dict(machine=m, ours_err=ours_err, scan=scan, match=match, sim_s=sim_s, t_ours=t_ours, t_cvode=t_cvode)
    if match is None:
        print("no CVODE tolerance of the scan is as accurate as ours")
    else:
        print("\n| integrator | max x error [mm] | max p error [% p_sup] | simulated s per wall s |")
        print("|---|---:|---:|---:|")
        print(f"| ours, 100 us, `advance` | {ours_err[0]:.3f} | {ours_err[1]:.3f} | {sim_s / t_ours:.1f} |")
        print(
            f"| CVODE BDF rtol {match['rtol']:g}, numba rhs | {match['x_mm']:.3f} | {match['p_pct']:.3f} | {sim_s / t_cvode:.2f} |"
        )
        print(f"\nratio at equal accuracy: {t_cvode / t_ours:.1f}x")
    os.makedirs(args.out, exist_ok=True)
    atomic_write_text(os.path.join(args.out, "anchor_cvode.json"), json.dumps(out, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
