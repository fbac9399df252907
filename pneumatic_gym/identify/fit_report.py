"""Outputs of an identification: params.json, fit.json, report.md and measured-vs-simulated figures.

Every file is written atomically (:mod:`pneumatic_gym.atomic`), and params.json last: a folder
holds a params.json only once its report, fit.json, randomization.json and figures are complete,
so a failed run never leaves a parameter set that ``ActuatorParams.load`` takes for a result.
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..atomic import atomic_path, atomic_write_text
from ..params import PARAMETER_TABLE, ActuatorParams
from . import ranges as R
from .fit import FitResult, rms_errors
from .logs import Log
from .ranges import RangeRow
from .sim import replay_log


def _fmt_rms(r: dict) -> str:
    p = "-" if r["p1_pct"] is None else f"{r['p1_pct']:.2f} / {r['p2_pct']:.2f}"
    return f"| {r['name']} | {r['duration_s']:.1f} | {r['x_mm']:.3f} | {p} |"


def markdown(
    res: FitResult,
    holdout: Sequence[dict] = (),
    truth: ActuatorParams | None = None,
    ranges: tuple[Sequence[RangeRow], float, float] | None = None,
) -> str:
    """The report: fitted values with 1-sigma and verdict, errors per log, the randomization
    ranges derived from them (``ranges``: rows, k, floor), settings."""
    s = res.settings
    lines = [
        "# System identification report",
        "",
        f"Logs fitted: {', '.join(s['logs'])}. Fitted fields: {len(res.fields)}; every other field keeps "
        'the base set\'s value. Load the result with `pneumatic_gym.ActuatorParams.load("params.json")` '
        "or train on it with `python train.py --nominal-params params.json --randomization randomization.json`.",
        "",
        "## Fitted parameters",
        "",
        "1-sigma from the Gauss-Newton covariance at the optimum (residual variance inflated by its "
        "autocorrelation time). It covers measurement noise, not model error: treat it as a lower bound.",
        "",
    ]
    head = "| field | unit | base | fitted | 1-sigma | rel. | search box | verdict |"
    sep = "|---|---|---|---|---|---|---|---|"
    if truth is not None:
        head = head.replace("| verdict |", "| true | error | verdict |")
        sep += "---|---|"
    lines += [head, sep]
    for f in res.fields:
        row = (
            f"| `{f.name}` | {PARAMETER_TABLE[f.name].unit} | {f.base:.4g} | {f.value:.4g} | {f.std:.2g} | "
            f"{100 * f.rel_std:.1f} % | [{f.lo:.3g}, {f.hi:.3g}] |"
        )
        if truth is not None:
            t = getattr(truth, f.name)
            err = f"{100 * (f.value - t) / t:+.1f} %" if t != 0 else f"{f.value - t:+.3g}"
            row += f" {t:.4g} | {err} |"
        lines.append(row + f" {f.verdict} |")
    ident = [f.name for f in res.fields if f.verdict == "identifiable"]
    lines += [
        "",
        f"Identifiable from these logs: {', '.join(f'`{n}`' for n in ident) or 'none'}. "
        "The others are set to values that fit, but other values fit as well: do not read them as "
        "measurements (randomization.json randomizes them over their search box).",
        "",
        "## Fit error per log",
        "",
        "RMS of the replay (the logged currents, from the logged initial state) minus the log; pressures "
        "in % of the supply pressure.",
        "",
        "| log | duration [s] | position RMS [mm] | p1 / p2 RMS [% p_sup] |",
        "|---|---|---|---|",
    ]
    lines += [_fmt_rms(r) for r in res.rms]
    if holdout:
        lines += [
            "",
            "Held-out logs (not fitted):",
            "",
            "| log | duration [s] | position RMS [mm] | p1 / p2 RMS [% p_sup] |",
            "|---|---|---|---|",
        ]
        lines += [_fmt_rms(r) for r in holdout]
    if ranges is not None:
        lines += ["", *R.markdown(*ranges)]
    lines += [
        "",
        "## Settings",
        "",
        f"Global stage: differential evolution, seed {s['seed']}, {s['maxiter']} generations of "
        f"{s['popsize']} candidates ({res.seconds_global:.0f} s); local: least_squares, "
        f"{s['polish_nfev']} evaluations at most ({res.seconds_local:.0f} s; {s['least_squares']}); "
        f"{res.evaluations} simulated candidates in all. Mean squared residual: base "
        f"{s['base_cost']:.4g}, final {res.cost_final:.4g}; global stage {res.cost_global:.4g} on the first "
        f"{s['global_seconds'] or 'all'} s of each log "
        f"(units: % of stroke, % of p_sup). Sensor delay assumed: {s['delay_samples']} samples.",
        "",
    ]
    return "\n".join(lines)


def figure(log: Log, params: ActuatorParams, path: Path, base: ActuatorParams | None = None) -> Path:
    """PNG of measured vs simulated position (and pressures where logged)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sets = [("fitted", params, "C1")] + ([("base", base, "C7")] if base is not None else [])
    sims = replay_log([p for _, p, _ in sets], log)
    n = 3 if log.has_pressures else 1  # index of the current axis: x, (p1, p2,) currents
    fig, ax = plt.subplots(n + 1, 1, figsize=(10, 2.4 * (n + 1)), sharex=True)
    t = log.t_s - log.t_s[0]
    ax[0].plot(t, 1e3 * log.x_m, "k", lw=1.2, label="measured")
    for j, (lab, _, c) in enumerate(sets):
        ax[0].plot(t, 1e3 * sims.x[j], c, lw=0.9, label=f"simulated ({lab})")
    ax[0].set_ylabel("x [mm]")
    ax[0].legend(loc="upper right", fontsize=8)
    if log.has_pressures:
        for meas, sim, lab in ((log.p1_pa, sims.p1, "p1"), (log.p2_pa, sims.p2, "p2")):
            k = 1 if lab == "p1" else 2
            ax[k].plot(t, np.asarray(meas) / 1e5, "k", lw=1.2, label=f"{lab} measured")
            for j, (name, _, c) in enumerate(sets):
                ax[k].plot(t, sim[j] / 1e5, c, lw=0.9, label=f"{lab} simulated ({name})")
            ax[k].set_ylabel(f"{lab} [bar abs]")
            ax[k].legend(loc="upper right", fontsize=8)
    ax[n].plot(t, log.i1_a, "C0", lw=0.8, label="i1")
    ax[n].plot(t, log.i2_a, "C2", lw=0.8, label="i2")
    ax[n].set_ylabel("current [A]")
    ax[n].set_xlabel("t [s]")
    ax[n].legend(loc="upper right", fontsize=8)
    ax[0].set_title(log.name)
    fig.tight_layout()
    with atomic_path(path) as tmp:  # the temporary name keeps .png: matplotlib reads the format off it
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


PARAMS = "params.json"
RANDOMIZATION = "randomization.json"


def check_out_dir(out: str | Path) -> Path:
    """Create the output folder ``out`` if needed and check that a file can be written there;
    ``OSError`` with a message naming the folder otherwise (run before minutes of fitting)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OSError(f"{out}: exists and is not a folder; give a folder (new or existing) for the outputs")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a parent that is a file, a read-only parent
        raise OSError(f"{out}: cannot create the output folder ({exc.strerror or exc})") from None
    try:  # a real write: access() says yes to root on a read-only mount
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise OSError(f"{out}: the output folder is not writable ({exc.strerror or exc})") from None
    return out


def write(
    out: Path,
    res: FitResult,
    logs: list[Log],
    holdout_logs: Sequence[Log] = (),
    base: ActuatorParams | None = None,
    truth: ActuatorParams | None = None,
    figures: bool = True,
    randomization_k: float = R.K_SIGMA,
    randomization_floor: float = R.FLOOR,
) -> dict:
    """Write one fit_<log>.png per log, fit.json, report.md, randomization.json (:mod:`.ranges`)
    and, last, params.json into ``out``."""
    ranges, rows = R.ranges_from_fit(res.fields, randomization_k, randomization_floor, params=res.params)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name in (PARAMS, RANDOMIZATION):  # a previous fit's: never paired with this run's report
        (out / name).unlink(missing_ok=True)
    ho = [rms_errors(lg, res.params, res.settings["delay_samples"]) for lg in holdout_logs]
    summary = _summary(res, ho, rows, randomization_k, randomization_floor)
    if figures:
        for lg in list(logs) + list(holdout_logs):
            figure(lg, res.params, out / f"fit_{Path(lg.name).stem}.png", base)
    atomic_write_text(out / "fit.json", json.dumps(summary, indent=1, default=float) + "\n")
    atomic_write_text(out / "report.md", markdown(res, ho, truth, (rows, randomization_k, randomization_floor)))
    R.save(ranges, out / RANDOMIZATION)
    res.params.save(out / PARAMS)  # last (see the module doc)
    return summary


def _summary(res: FitResult, ho: list[dict], rows: Sequence[RangeRow], k: float, floor: float) -> dict:
    """fit.json."""
    return {
        "fields": [f.__dict__ for f in res.fields],
        "rms": res.rms,
        "holdout_rms": ho,
        "correlation": np.round(res.correlation, 4).tolist(),
        "seconds_global": res.seconds_global,
        "seconds_local": res.seconds_local,
        "evaluations": res.evaluations,
        "settings": res.settings,
        "cost_global": res.cost_global,
        "cost_final": res.cost_final,
        "randomization": {"k_sigma": k, "floor": floor, "fields": [r.__dict__ for r in rows]},
    }
