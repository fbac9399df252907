"""Simulator benchmark: throughput, accuracy and start-up of the numba kernels vs scipy.

One run measures, on the same machine state (full ``paper`` model, 1 ms control intervals):
  * simulated seconds per wall second of ``advance`` (single actuator) and ``advance_batch``
    (N = 1, 16, 256, serial and parallel), best and median of repeats, plus CPU time;
  * the same for ``scipy.integrate.solve_ivp`` (LSODA, RK45) on the same equations written
    in plain Python (``bench/pymodel.py``), one ``solve_ivp`` call per 1 ms chunk, the pipe
    delay read from the dense output of earlier chunks (``bench/scipy_baseline.py``);
  * the accuracy of each against a converged reference (our integrator at step/16), on
    (a)-(d) and (g)-(h): max position error [mm], max pressure error [% of p_sup], and how
    well that reference agrees with a tight-tolerance LSODA run;
  * an accuracy-vs-step table of our integrator (the evidence for ``DEFAULT_DT_S``);
  * import + first simulation with a warm numba cache, in a fresh subprocess.
Markdown to stdout, JSON to ``--out`` (default results/bench).

    python -m bench.bench_simulator [--quick] [--out results/bench]
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import pneumatic_gym as pg
from bench.pymodel import check_against_kernel
from bench.scipy_baseline import run_scenario
from pneumatic_gym import cli
from pneumatic_gym import layout as L
from pneumatic_gym.integrator import advance, advance_batch
from pneumatic_gym.params import pack_batch
from pneumatic_gym.state import empty_history, initial_state

CTRL_S = 1e-3
ACC_KEYS = "abcdgh"


def machine() -> dict:
    model = "?"
    try:
        model = next(ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return dict(
        cpu=model,
        cores=os.cpu_count(),
        python=platform.python_version(),
        numpy=np.__version__,
        numba=__import__("numba").__version__,
        scipy=__import__("scipy").__version__,
        load_avg=os.getloadavg(),
    )


def _currents(k):
    """Bang-bang +-0.5 A, switching every 150 ms: full-speed strokes, impacts, both valves busy."""
    i = 0.5 if (k // 150) % 2 == 0 else -0.5
    return i, -i


def throughput_single(P, h, t_sim, reps):
    n_sub = int(round(CTRL_S / h))
    n = int(round(t_sim / CTRL_S))
    prm, walls, cpus = P.pack(), [], []
    for _ in range(reps):
        s, hist, d = initial_state(P, x0_m=-P.stroke_m / 2), empty_history(P, h), np.zeros(L.ND)
        advance(s, hist, prm, 0.0, 0.0, 0.0, h, 1, d)
        w0, c0 = time.perf_counter(), time.process_time()
        for k in range(n):
            i1, i2 = _currents(k)
            advance(s, hist, prm, i1, i2, 0.0, h, n_sub, d)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return dict(
        us_per_interval_best=1e6 * min(walls) / n,
        us_per_interval_median=1e6 * float(np.median(walls)) / n,
        sim_s_per_wall_s_best=t_sim / min(walls),
        sim_s_per_wall_s_median=t_sim / float(np.median(walls)),
        sim_s_per_cpu_s_best=t_sim / min(cpus),
    )


def throughput_batch(P, h, n_act, parallel, t_sim, reps):
    n_sub = int(round(CTRL_S / h))
    n = int(round(t_sim / CTRL_S))
    ps = [P.replace(load_mass_kg=float(m)) for m in np.linspace(0.0, 2.0, n_act)]
    hl = max(empty_history(p, h).shape[0] for p in ps)
    prms = pack_batch(ps)
    walls = []
    for _ in range(reps):
        st = np.stack([initial_state(p, x0_m=-p.stroke_m / 2) for p in ps])
        hs, dg = np.zeros((n_act, hl, L.NHIST)), np.zeros((n_act, L.ND))
        cur, f = np.zeros((n_act, 2)), np.zeros(n_act)
        advance_batch(st, hs, prms, cur, f, h, 1, dg, parallel=parallel)
        w0 = time.perf_counter()
        for k in range(n):
            cur[:, 0], cur[:, 1] = _currents(k)
            advance_batch(st, hs, prms, cur, f, h, n_sub, dg, parallel=parallel)
        walls.append(time.perf_counter() - w0)
    return dict(
        n=n_act,
        parallel=parallel,
        us_per_interval_best=1e6 * min(walls) / n,
        actuator_s_per_wall_s_best=n_act * t_sim / min(walls),
        actuator_s_per_wall_s_median=n_act * t_sim / float(np.median(walls)),
    )


def errors(ts, xs, p1s, p2s, ref, psup):
    """Max |x - x_ref| [mm] and max |p - p_ref| [% p_sup] at the common sample times."""
    idx = np.round(ts / 1e-4).astype(int)
    ok = idx < len(ref.t)
    idx = idx[ok]
    ex = np.max(np.abs(xs[ok] - ref.x[idx])) * 1e3
    ep = max(np.max(np.abs(p1s[ok] - ref.p1[idx])), np.max(np.abs(p2s[ok] - ref.p2[idx]))) / psup * 100
    return float(ex), float(ep)


def ours(kw, h):
    tr = pg.simulate(**kw, dt_s=h)
    return tr.t, tr.x, tr.p1, tr.p2


def import_time(reps=3):
    code = (
        "import time; t=time.perf_counter(); import pneumatic_gym as pg; "
        "pg.simulate(pg.ActuatorParams.paper(), 0.01, (0.5, -0.5)); print(time.perf_counter()-t)"
    )

    def run() -> float:
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        return float(res.stdout.strip().splitlines()[-1])

    run()  # warms the cache
    return min(run() for _ in range(reps))


@dataclass
class Args:
    """Throughput, accuracy and start-up of the numba kernels vs scipy's solve_ivp."""

    quick: bool = False
    """short runs (smoke test of the benchmark)"""
    out: str = "results/bench"
    """folder of the JSON results"""


def main(argv=None):
    a = cli.parse(Args, argv, description=__doc__, prog="python -m bench.bench_simulator")
    q = a.quick
    P = pg.ActuatorParams.paper()
    h = pg.DEFAULT_DT_S
    psup = P.supply_pressure_pa
    res = dict(machine=machine(), default_dt_s=h, control_interval_s=CTRL_S)
    res["pymodel_vs_kernel_max_rel_diff"] = check_against_kernel(P)

    # --- throughput -----------------------------------------------------------------
    reps = 3 if q else 7
    res["single"] = throughput_single(P, h, 0.3 if q else 3.0, reps)
    res["batch"] = [
        throughput_batch(P, h, n, par, 0.05 if q else 0.3, 3 if q else 5) for n in (1, 16, 256) for par in (False, True)
    ]

    # --- accuracy: ours, reference, solve_ivp ------------------------------------------
    dur = 0.03 if q else 0.1
    variants = [("LSODA", 1e-3), ("LSODA", 1e-6), ("RK45", 1e-3)]
    runs = pg.paper_scenarios(P)
    acc, ivp_time = {}, {f"{m} rtol={r:g}": [0.0, 0.0, 0] for m, r in variants}
    for key in ACC_KEYS:
        kw = dict(runs[key], duration_s=dur)
        ref = pg.simulate(**kw, dt_s=h / 16)
        row = {"ours h=%gus" % (h * 1e6): errors(*ours(kw, h), ref, psup)}
        t0 = time.perf_counter()
        ts, ys, _ = run_scenario(kw, "LSODA", 1e-9 if not q else 1e-7)
        row["LSODA tight (vs ours h/16)"] = errors(ts, ys[:, L.X], ys[:, L.P1], ys[:, L.P2], ref, psup)
        for m, r in variants:
            t0 = time.perf_counter()
            ts, ys, nr = run_scenario(kw, m, r)
            el = time.perf_counter() - t0
            name = f"{m} rtol={r:g}"
            ivp_time[name][0] += dur
            ivp_time[name][1] += el
            ivp_time[name][2] += nr
            row[name] = errors(ts, ys[:, L.X], ys[:, L.P1], ys[:, L.P2], ref, psup)
        acc[key] = row
    res["accuracy_duration_s"] = dur
    res["accuracy"] = acc
    res["solve_ivp_throughput"] = {
        k: dict(sim_s_per_wall_s=v[0] / v[1], rhs_evals_per_sim_s=v[2] / v[0]) for k, v in ivp_time.items()
    }

    # --- accuracy vs step (evidence for DEFAULT_DT_S) ---------------------------------------
    steps = [100e-6, 50e-6, 25e-6, 12.5e-6]
    table = {}
    for hh in steps:
        worst = {}
        for key in ACC_KEYS:
            kw = dict(runs[key], duration_s=dur if q else runs[key]["duration_s"])
            ref = pg.simulate(**kw, dt_s=h / 16)
            worst[key] = errors(*ours(kw, hh), ref, psup)
        cost = throughput_single(P, hh, 0.1 if q else 0.5, 3)["us_per_interval_best"]
        table["%g" % (hh * 1e6)] = dict(errors=worst, us_per_interval=cost)
    res["step_table"] = table
    res["import_first_sim_warm_s"] = import_time()
    res["machine"]["load_avg_end"] = os.getloadavg()

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_simulator.json").write_text(json.dumps(res, indent=1))
    print(report(res))


def report(r) -> str:
    m = r["machine"]
    s = r["single"]
    lines = [
        f"Machine: {m['cpu']}, {m['cores']} cores (shared; load avg {m['load_avg'][0]:.1f} -> "
        f"{m['load_avg_end'][0]:.1f}), Python {m['python']}, numba {m['numba']}, scipy {m['scipy']}",
        f"Full paper model, 1 ms control intervals, h = {r['default_dt_s'] * 1e6:g} us. "
        f"Python model vs kernel: max rel. diff {r['pymodel_vs_kernel_max_rel_diff']:.1e}.",
        "",
        "| integrator | sim-s per wall-s | us per 1 ms interval |",
        "|---|---:|---:|",
        f"| ours, single actuator (`advance`) | {s['sim_s_per_wall_s_best']:.0f} (median {s['sim_s_per_wall_s_median']:.0f}) "
        f"| {s['us_per_interval_best']:.1f} |",
    ]
    for b in r["batch"]:
        lines.append(
            f"| ours, batch N={b['n']} {'parallel' if b['parallel'] else 'serial'} | "
            f"{b['actuator_s_per_wall_s_best']:.0f} actuator-s (median {b['actuator_s_per_wall_s_median']:.0f}) "
            f"| {b['us_per_interval_best']:.1f} |"
        )
    best_ivp = 0.0
    for k, v in r["solve_ivp_throughput"].items():
        best_ivp = max(best_ivp, v["sim_s_per_wall_s"])
        lines.append(f"| solve_ivp {k}, Python rhs | {v['sim_s_per_wall_s']:.4f} | {1e3 / v['sim_s_per_wall_s']:.0f} |")
    lines += [
        "",
        f"Speed-up, single actuator vs the fastest solve_ivp variant: "
        f"{s['sim_s_per_wall_s_best'] / best_ivp:.0f}x. Import + first simulation, warm cache: "
        f"{r['import_first_sim_warm_s']:.2f} s.",
        "",
    ]
    keys = list(next(iter(r["accuracy"].values())).keys())
    lines += [
        f"Accuracy over the first {r['accuracy_duration_s'] * 1e3:g} ms vs ours at h/16: "
        "max position error [mm] / max pressure error [% p_sup]",
        "",
        "| scenario | " + " | ".join(keys) + " |",
        "|---|" + "---:|" * len(keys),
    ]
    for sc, row in r["accuracy"].items():
        lines.append(f"| ({sc}) | " + " | ".join(f"{row[k][0]:.3f} / {row[k][1]:.2f}" for k in keys) + " |")
    lines += [
        "",
        "Accuracy vs step (whole scenarios, vs h = %g us): max over (a)-(d), (g)-(h)" % (r["default_dt_s"] * 1e6 / 16),
        "",
        "| step [us] | max pos. err [mm] | max p err [% p_sup] | worst scenario | us per 1 ms |",
        "|---:|---:|---:|---|---:|",
    ]
    for hh, v in r["step_table"].items():
        e = v["errors"]
        wk = max(e, key=lambda k: e[k][1])
        lines.append(
            f"| {hh} | {max(x[0] for x in e.values()):.3f} | {max(x[1] for x in e.values()):.2f} | ({wk}) | {v['us_per_interval']:.1f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
