"""Command line of :mod:`pneumatic_gym.identify`.

    python -m pneumatic_gym.identify LOG.csv [LOG2.csv ...] --out DIR [--fit F1,F2] [--base paper|FILE.json]
    python -m pneumatic_gym.identify --design OUT.csv [--duration-s 20] [--seed 0]
    python -m pneumatic_gym.identify --synth OUT.csv [--duration-s 20] [--seed 1] [--no-pressures]

The first form writes DIR/params.json (load with ``ActuatorParams.load``), DIR/randomization.json
(domain-randomization ranges from the fit's sigmas, for ``train.py --randomization``), DIR/fit.json,
DIR/report.md and DIR/fit_<log>.png; ``--holdout`` logs are replayed and reported, not fitted.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..params import ActuatorParams
from .fit import DEFAULT_FIT, default_fit, fit
from .logs import MAX_CURRENT_A, LogError, read_log, write_log
from .ranges import FLOOR as RANDOMIZATION_FLOOR
from .ranges import K_SIGMA as RANDOMIZATION_K
from .ranges import check_settings


def base_params(spec: str) -> ActuatorParams:
    """A preset name (``paper``) or a JSON file written by ``ActuatorParams.save``."""
    if spec == "paper":
        return ActuatorParams.paper()
    path = Path(spec)
    if not path.exists():
        raise SystemExit(f"--base {spec!r}: neither the preset 'paper' nor an existing JSON file")
    return ActuatorParams.load(path)


def _bounds(items: list[str]) -> dict:
    out = {}
    for it in items:
        try:
            name, rng = it.split("=")
            lo, hi = (float(v) for v in rng.split(":"))
        except ValueError:
            raise SystemExit(f"--bounds {it!r}: expected FIELD=LO:HI in SI units") from None
        out[name] = (lo, hi)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m pneumatic_gym.identify",
        description=__doc__.split("\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__,
    )
    ap.add_argument("logs", nargs="*", type=Path, help="logs to fit (CSV or NPZ, SI columns)")
    ap.add_argument("--out", type=Path, help="output folder of the fit")
    ap.add_argument(
        "--fit",
        default=None,
        help=f"comma-separated fields to fit (default: {','.join(DEFAULT_FIT)}; with valve_flow_model = 1 in the "
        "base, the ISO 6358 conductances and critical ratios instead of the discharge coefficients)",
    )
    ap.add_argument("--base", default="paper", help="starting/fixed parameter set: 'paper' or a params JSON")
    ap.add_argument("--bounds", nargs="*", default=[], metavar="FIELD=LO:HI", help="search box overrides [SI]")
    ap.add_argument("--holdout", nargs="*", type=Path, default=[], help="logs to validate on (not fitted)")
    ap.add_argument(
        "--maxiter",
        type=int,
        default=None,
        help="differential-evolution generations (0: local only; default 40, 80 if no log has pressures)",
    )
    ap.add_argument("--popsize", type=int, default=64, help="candidates per generation")
    ap.add_argument(
        "--polish-nfev",
        type=int,
        default=None,
        help="least_squares evaluations (default 40, 80 if no log has pressures)",
    )
    ap.add_argument(
        "--global-seconds",
        type=float,
        default=6.0,
        help="the global stage fits the first this many seconds of each log (0: all)",
    )
    ap.add_argument("--seed", type=int, default=None, help="seed (fit: 0, design: 0, synth: 1)")
    ap.add_argument("--delay-samples", type=int, default=0, help="known sensor delay [samples] to model")
    ap.add_argument("--max-current-a", type=float, default=MAX_CURRENT_A, help="valve current limit [A]")
    ap.add_argument("--parallel", action="store_true", help="numba-parallel batches (idle multi-core machines)")
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument(
        "--randomization-k",
        type=float,
        default=RANDOMIZATION_K,
        help="randomization.json: half-width of a fitted field's range in fit sigmas (default %(default)g)",
    )
    ap.add_argument(
        "--randomization-floor",
        type=float,
        default=RANDOMIZATION_FLOOR,
        help="randomization.json: smallest half-width relative to the fitted value, in [0, 1) (default %(default)g)",
    )
    ap.add_argument("--design", type=Path, metavar="OUT.csv", help="write an excitation design and exit")
    ap.add_argument("--synth", type=Path, metavar="OUT.csv", help="write a synthetic log of the hidden plant and exit")
    ap.add_argument("--duration-s", type=float, default=20.0, help="design/synth duration [s]")
    ap.add_argument("--no-pressures", action="store_true", help="synth: position-only log")
    a = ap.parse_args(argv)
    base = base_params(a.base)
    if a.design:
        from .design import design

        d = design(a.duration_s, seed=0 if a.seed is None else a.seed, params=base, max_current_a=a.max_current_a)
        a.design.parent.mkdir(parents=True, exist_ok=True)
        d.write_csv(a.design)
        print(
            f"wrote {a.design}: {a.duration_s:g} s, |i| <= {max(abs(d.i1_a).max(), abs(d.i2_a).max()):.3g} A, "
            f"nominal plant within {1e3 * 0.005:g} mm of a stop {100 * d.at_stop_fraction:.1f} % of the time"
        )
        return 0
    if a.synth:
        from .synth import synth_log

        seed = 1 if a.seed is None else a.seed
        log = synth_log(duration_s=a.duration_s, seed=seed, pressures=not a.no_pressures, name=a.synth.name)
        write_log(log, a.synth)
        print(f"wrote {a.synth}: {a.duration_s:g} s of the hidden plant (pneumatic_gym.identify.synth)")
        return 0
    if not a.logs or a.out is None:
        ap.error("give LOG files and --out DIR (or --design / --synth)")
    try:  # before the fit, which takes minutes
        check_settings(a.randomization_k, a.randomization_floor, ("--randomization-k", "--randomization-floor"))
    except ValueError as exc:
        ap.error(str(exc))
    try:
        logs = [read_log(p, base, a.max_current_a) for p in a.logs]
        holdout = [read_log(p, base, a.max_current_a) for p in a.holdout]
    except LogError as exc:
        raise SystemExit(f"error: {exc}") from None
    names = list(default_fit(base)) if a.fit is None else [n.strip() for n in a.fit.split(",") if n.strip()]
    budget = 40 if any(lg.has_pressures for lg in logs) else 80  # position-only fits converge slower (docs)
    a.maxiter = budget if a.maxiter is None else a.maxiter
    a.polish_nfev = budget if a.polish_nfev is None else a.polish_nfev
    t0 = time.time()
    try:
        res = fit(
            logs,
            base,
            names,
            bounds=_bounds(a.bounds),
            seed=0 if a.seed is None else a.seed,
            maxiter=a.maxiter,
            popsize=a.popsize,
            polish_nfev=a.polish_nfev,
            global_seconds=a.global_seconds or None,
            delay_samples=a.delay_samples,
            parallel=a.parallel,
            verbose=True,
        )
    except ValueError as exc:
        raise SystemExit(f"error: {exc}") from None
    from .report import write

    write(
        a.out,
        res,
        logs,
        holdout,
        base=base,
        figures=not a.no_figures,
        randomization_k=a.randomization_k,
        randomization_floor=a.randomization_floor,
    )
    print((a.out / "report.md").read_text())
    print(f"wrote {a.out}/params.json, randomization.json, report.md, fit.json ({time.time() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
