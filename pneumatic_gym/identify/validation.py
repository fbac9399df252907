"""The validation study of docs/identification.md: fit synthetic logs of the hidden plant.

    python -m pneumatic_gym.identify.validation [--out runs/ident_validation] [--duration-s 20]
        [--maxiter 40] [--popsize 64] [--polish-nfev 40]

Fits one log (seed 1) of ``synth.hidden_params()`` with the default field set, once with
position and pressures, once with position only, and once with position and pressures
modelling the sensors' one-sample delay (``delay_samples=1``), and replays a held-out log
(seed 2: other reference levels, other dither, other noise) with each result. Writes
``validation.md`` (the tables of the docs) and each fit's report folder.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from .. import cli
from ..atomic import atomic_write_text
from ..params import PARAMETER_TABLE, ActuatorParams
from . import fit_report
from .args import MIN_SYNTH_S, check_count, check_duration
from .fit import DEFAULT_FIT, FitSettings, fit, rms_errors
from .fit_report import check_out_dir
from .synth import HIDDEN_CHANGES, hidden_params, synth_log


@dataclass
class Args:
    """Fit synthetic logs of the hidden plant three ways and write validation.md (docs/identification.md)."""

    out: str = "runs/ident_validation"
    """folder of validation.md and of each fit's report (case1, case2, case3)"""
    duration_s: float = 20.0
    """length of the fitted and of the held-out log [s]"""
    maxiter: int = 40
    """differential-evolution generations per fit"""
    popsize: int = 64
    """candidates per generation"""
    polish_nfev: int = 40
    """least_squares evaluations per fit"""

    def __post_init__(self):
        check_duration(self.duration_s, MIN_SYNTH_S, "a log needs 3 samples at 1 kHz", closed=True)
        check_count("--maxiter", self.maxiter, 0)
        check_count("--popsize", self.popsize, 1)
        check_count("--polish-nfev", self.polish_nfev, 1)


PROG = "python -m pneumatic_gym.identify.validation"


def main(argv=None) -> int:
    a = cli.parse(Args, argv, description=__doc__, prog=PROG)
    try:
        out = check_out_dir(a.out)  # before three fits of minutes each
    except OSError as exc:
        print(f"{PROG}: error: --out {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    held = synth_log(duration_s=a.duration_s, seed=2, name="heldout_seed2")
    load0 = os.getloadavg()
    rows, results = run_cases(a, out, held)
    md = markdown(a, rows, results, held, load0, os.getloadavg())
    atomic_write_text(out / "validation.md", "\n".join(md) + "\n")
    print("\n".join(md))
    return 0


def cases(duration_s: float) -> dict[str, tuple]:
    """{label: (log, modelled delay)}: one log (seed 1) with and without its pressures."""
    train = synth_log(duration_s=duration_s, seed=1, name="train_seed1")
    return {
        "position + pressures": (train, 0),
        "position only": (dataclasses.replace(train, p1_pa=None, p2_pa=None), 0),
        "position + pressures, sensor delay modelled": (train, 1),
    }


def run_cases(a: Args, out: Path, held) -> tuple[list[tuple], dict]:
    """(one row per case: label, held-out errors, seconds, evaluations; {label: FitResult})."""
    hidden, base = hidden_params(), ActuatorParams.paper()
    settings = FitSettings(maxiter=a.maxiter, popsize=a.popsize, polish_nfev=a.polish_nfev, verbose=True)
    rows: list[tuple] = []
    results: dict = {}
    for label, (log, delay) in cases(a.duration_s).items():
        t0 = time.time()
        res = fit([log], base, DEFAULT_FIT, settings, delay_samples=delay)
        secs = time.time() - t0
        results[label] = res
        fit_report.write(out / f"case{len(rows) + 1}", res, [log], [held], base=base, truth=hidden)
        ho = rms_errors(held, res.params)  # judged like the others: against the logged (delayed) values
        rows.append((label, ho, secs, res.evaluations))
        print(
            f"{label}: held-out x {ho['x_mm']:.3f} mm, p1 {ho['p1_pct']:.2f} %, p2 {ho['p2_pct']:.2f} % "
            f"of p_sup; {secs:.0f} s",
            flush=True,
        )
    return rows, results


def markdown(a: Args, rows: list[tuple], results: dict, held, load0, load1) -> list[str]:
    """validation.md: the held-out errors per case, then the fitted fields against the truth."""
    hidden, base = hidden_params(), ActuatorParams.paper()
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
        *field_table(results, hidden, base),
    ]
    return md


def field_table(results: dict, hidden: ActuatorParams, base: ActuatorParams) -> list[str]:
    md = [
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
    return md


if __name__ == "__main__":
    raise SystemExit(main())
