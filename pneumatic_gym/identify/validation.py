"""The validation study of docs/identification.md: fit synthetic logs of the hidden plant.

    python -m pneumatic_gym.identify.validation [--out runs/ident_validation] [--duration-s 20]

Fits one log (seed 1) of ``synth.hidden_params()`` with the default field set, once with
position and pressures, once with position only, and once with position and pressures
modelling the sensors' one-sample delay (``delay_samples=1``), and replays a held-out log
(seed 2: other reference levels, other dither, other noise) with each result. Writes
``validation.md`` (the tables of the docs) and each fit's report folder.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import time
from pathlib import Path

from ..params import PARAMETER_TABLE, ActuatorParams
from . import report
from .fit import DEFAULT_FIT, fit, rms_errors
from .synth import HIDDEN_CHANGES, hidden_params, synth_log


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pneumatic_gym.identify.validation", description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("runs/ident_validation"))
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--maxiter", type=int, default=40)
    ap.add_argument("--popsize", type=int, default=64)
    ap.add_argument("--polish-nfev", type=int, default=40)
    a = ap.parse_args(argv)
    hidden, base = hidden_params(), ActuatorParams.paper()
    train = synth_log(duration_s=a.duration_s, seed=1, name="train_seed1")
    held = synth_log(duration_s=a.duration_s, seed=2, name="heldout_seed2")
    cases = {
        "position + pressures": (train, 0),
        "position only": (dataclasses.replace(train, p1_pa=None, p2_pa=None), 0),
        "position + pressures, sensor delay modelled": (train, 1),
    }
    load0 = os.getloadavg()
    rows: list[tuple] = []
    results: dict = {}
    for label, (log, delay) in cases.items():
        t0 = time.time()
        res = fit(
            [log],
            base,
            DEFAULT_FIT,
            maxiter=a.maxiter,
            popsize=a.popsize,
            polish_nfev=a.polish_nfev,
            delay_samples=delay,
            verbose=True,
        )
        secs = time.time() - t0
        results[label] = res
        report.write(a.out / f"case{len(rows) + 1}", res, [log], [held], base=base, truth=hidden)
        ho = rms_errors(held, res.params)  # judged like the others: against the logged (delayed) values
        rows.append((label, ho, secs, res.evaluations))
        print(
            f"{label}: held-out x {ho['x_mm']:.3f} mm, p1 {ho['p1_pct']:.2f} %, p2 {ho['p2_pct']:.2f} % "
            f"of p_sup; {secs:.0f} s",
            flush=True,
        )
    load1 = os.getloadavg()
    ho_base, ho_true = rms_errors(held, base), rms_errors(held, hidden)
    md = [
        f"# Identification validation ({a.duration_s:g} s logs)",
        "",
        f"Machine: {os.cpu_count()} CPU cores, {platform.processor() or platform.machine()}, load average "
        f"{load0[0]:.1f} at the start and {load1[0]:.1f} at the end (the cores were shared).",
        "",
        "| fitted on | held-out position RMS [mm] | held-out p1 / p2 RMS [% p_sup] | fit runtime [s] | simulated candidates |",
        "|---|---|---|---|---|",
    ]
    for label, ho, secs, ev in rows:
        md.append(f"| {label} | {ho['x_mm']:.3f} | {ho['p1_pct']:.2f} / {ho['p2_pct']:.2f} | {secs:.0f} | {ev} |")
    md += [
        f"| (`paper` preset, not fitted) | {ho_base['x_mm']:.3f} | {ho_base['p1_pct']:.2f} / {ho_base['p2_pct']:.2f} | - | - |",
        f"| (hidden plant itself: the noise and delay floor) | {ho_true['x_mm']:.3f} | "
        f"{ho_true['p1_pct']:.2f} / {ho_true['p2_pct']:.2f} | - | - |",
        "",
        "| field | unit | `paper` | hidden | fitted (pos. + p) | verdict | fitted (pos. only) | verdict | "
        "fitted (pos. + p, delay modelled) | verdict |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    a_f = {f.name: f for f in results["position + pressures"].fields}
    b_f = {f.name: f for f in results["position only"].fields}
    c_f = {f.name: f for f in results["position + pressures, sensor delay modelled"].fields}
    for n in DEFAULT_FIT:
        t = getattr(hidden, n)

        def cell(f, t=t):
            err = f" ({100 * (f.value - t) / t:+.0f} %)" if t else ""
            return f"{f.value:.4g} ± {f.std:.2g}{err}"

        mark = "" if n in HIDDEN_CHANGES else " (= paper)"
        md.append(
            f"| `{n}` | {PARAMETER_TABLE[n].unit} | {getattr(base, n):.4g} | {t:.4g}{mark} | {cell(a_f[n])} | "
            f"{a_f[n].verdict} | {cell(b_f[n])} | {b_f[n].verdict} | {cell(c_f[n])} | {c_f[n].verdict} |"
        )
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "validation.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
