"""Calibrate the unknown parameters so that simulations (a)-(l) reproduce the paper's figures.

    python -m studies.calibrate [--maxiter 50] [--popsize 7] [--seed 2] [--out runs/calibration]

Differential evolution (scipy, one worker, seeded, fixed number of generations; ``--ray``:
each generation's candidates as parallel Ray tasks, pneumatic_gym/ray_backend.py) and then a
bounded Powell polish from its best (fixed evaluation budget), so the result is reproducible
and bounded: about 8,000 evaluations of (a)-(l), 0.14-0.2 s each, 20-30 min on one core,
over the ranges of :mod:`studies.space`, minimizing the weighted sum of squared
normalized distances of :mod:`pneumatic_gym.paper.figures`. Every evaluation is archived, and the
archive gives the trade-off evidence: for each pair of figure groups, the best both-at-once
distance any evaluated set reached (``tradeoff.md``). Then it rewrites
``pneumatic_gym/data/paper_preset.json`` with the best set, every field's source and note,
and the per-figure report under "calibration".
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

if __package__ in (None, ""):  # studies/ is a folder of the checkout, not an installed package
    raise SystemExit("run from the repository root as: python -m studies.calibrate")

import numpy as np
from scipy.optimize import differential_evolution, minimize

import pneumatic_gym as pg
from pneumatic_gym import cli
from pneumatic_gym.paper import figures as F
from studies import preset_io
from studies import space as S
from studies import tradeoff as T


def candidate_rows(u: np.ndarray) -> tuple[pg.ActuatorParams, list[dict], float]:
    """(parameters, figure rows, objective) of the unit-cube point ``u``."""
    params = S.to_params(S.from_unit(u))
    trajs = F.run_paper(params, on_fault="ignore")
    rows = F.evaluate(trajs, 0.5 * params.stroke_m)
    faults = sum(tr.fault != 0 for tr in trajs.values())
    return params, rows, F.objective(rows) + 100.0 * faults


def candidate_objective(u: np.ndarray) -> tuple[float, np.ndarray]:
    """(objective, figure distances) of ``u``: what a parallel worker returns (--ray)."""
    _, rows, obj = candidate_rows(u)
    return obj, np.array([r["distance"] for r in rows])


class Evaluator:
    """Objective on the unit cube that archives every evaluation's figure distances."""

    def __init__(self):
        self.u: list[np.ndarray] = []
        self.dist: list[np.ndarray] = []
        self.obj: list[float] = []

    def rows(self, u: np.ndarray) -> tuple[pg.ActuatorParams, list[dict], float]:
        return candidate_rows(u)

    def record(self, u: np.ndarray, obj: float, dist: np.ndarray | None) -> None:
        self.u.append(np.array(u))
        self.dist.append(np.full(len(F.FIGURES), np.inf) if dist is None else np.asarray(dist))
        self.obj.append(obj)

    def __call__(self, u: np.ndarray) -> float:
        obj, dist = candidate_objective(u)
        self.record(u, obj, dist)
        return obj


@dataclass
class Args:
    """Calibrate the paper preset: differential evolution, then a bounded Powell polish."""

    maxiter: int = 50
    """DE generations"""
    popsize: int = 7
    """DE population per parameter"""
    seed: int = 2
    """seed of the DE search"""
    out: str = "runs/calibration"
    """folder of the archive (archive.npz, meta.json) and the reports"""
    preset: bool = True
    """rewrite pneumatic_gym/data/paper_preset.json with the best set"""
    polish_evals: int = 1200
    """evaluations per Powell round"""
    polish_rounds: int = 2
    """Powell restarts from the best"""
    polish_only: bool = False
    """skip DE: run the Powell stage from the archive (and meta.json) in --out"""
    report_only: bool = False
    """skip the search: re-evaluate the best set of an existing archive in --out"""
    ray: bool = False
    """evaluate each DE generation's candidates in parallel as Ray tasks (scipy then updates the population once per generation: another, equally seeded, search path)"""
    address: str | None = None
    """Ray cluster to attach to (auto or HEAD:6379); implies --ray"""
    workers: int | None = None
    """CPUs of the local Ray instance (default: all cores)"""

    def __post_init__(self):
        for k in ("maxiter", "popsize", "polish_evals"):
            if getattr(self, k) < 1:
                raise ValueError(f"--{k.replace('_', '-')} = {getattr(self, k)}: must be >= 1")
        if self.polish_rounds < 0:
            raise ValueError(f"--polish-rounds = {self.polish_rounds}: must be >= 0")
        if self.workers is not None and self.workers < 1:
            raise ValueError(f"--workers = {self.workers}: must be >= 1")


def main(argv=None) -> int:
    args = cli.parse(Args, argv, description=__doc__, prog="python -m studies.calibrate")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.report_only:
        return finish(out, write=args.preset)
    if args.polish_only:
        return polish(out, args.polish_evals, args.polish_rounds, write=args.preset)
    ev = Evaluator()
    t0 = time.time()
    gen = [0]

    def progress(xk, convergence=0.0):
        gen[0] += 1
        print(
            f"gen {gen[0]:3d}  evals {len(ev.obj):5d}  best {min(ev.obj):8.3f}  {time.time() - t0:6.0f} s", flush=True
        )

    parallel = dict(workers=1, updating="immediate")
    if args.ray or args.address:  # the candidates of a generation at once; the archive stays here
        from pneumatic_gym.ray_backend import Engine, ObjectiveMap, RayMissingError

        try:
            engine = Engine(use_ray=True, address=args.address, workers=args.workers, log=lambda s: None)
        except RayMissingError as exc:
            raise SystemExit(f"calibrate.py: error: {exc}") from None
        print(f"evaluating candidates on {engine.describe()}", flush=True)
        parallel = dict(workers=ObjectiveMap(candidate_objective, engine, ev.record), updating="deferred")
    res = differential_evolution(
        ev,
        bounds=[(0.0, 1.0)] * len(S.SPACE),
        seed=args.seed,
        maxiter=args.maxiter,
        popsize=args.popsize,
        init="latinhypercube",
        mutation=(0.5, 1.0),
        recombination=0.7,
        polish=False,
        tol=0.0,
        callback=progress,
        **parallel,
    )
    meta = dict(
        method="scipy.optimize.differential_evolution, then bounded Powell from its best",
        **({"updating": "deferred (--ray)"} if parallel["workers"] != 1 else {}),
        seed=args.seed,
        maxiter=args.maxiter,
        popsize=args.popsize,
        de_evaluations=len(ev.obj),
        de_seconds=round(time.time() - t0, 1),
        de_message=str(res.message),
    )
    save(out, ev, meta)
    return polish(out, args.polish_evals, args.polish_rounds, write=args.preset)


def save(out: Path, ev: Evaluator, meta: dict) -> None:
    np.savez(
        out / "archive.npz",
        u=np.array(ev.u),
        dist=np.array(ev.dist),
        obj=np.array(ev.obj),
        keys=np.array([f.key for f in F.FIGURES]),
        names=np.array(S.NAMES),
    )
    (out / "meta.json").write_text(json.dumps(meta, indent=1))


def _need_archive(out: Path) -> None:
    if not (out / "archive.npz").exists():
        raise SystemExit(
            f"{out / 'archive.npz'} not found: --report-only and --polish-only need a calibration run's folder"
        )


def polish(out: Path, max_evals: int, rounds: int = 2, write: bool = True) -> int:
    """Stage 2: bounded Powell from the archive's best (DE finds the basin, not its floor:
    e.g. its best sat at V02 = 1.2 cm3 with the 250 N hit at 1.1 MPa, while moving V02 alone
    to 0.3 cm3 lowered the objective). Its evaluations join the archive."""
    _need_archive(out)
    arc = np.load(out / "archive.npz")
    meta = json.loads((out / "meta.json").read_text())
    ev = Evaluator()
    ev.u, ev.dist, ev.obj = list(arc["u"]), list(arc["dist"]), list(arc["obj"])
    for _ in range(rounds):  # a restart renews Powell's directions, which often gains more
        n0, t0 = len(ev.obj), time.time()
        x0 = ev.u[int(np.argmin(ev.obj))]
        res = minimize(
            ev,
            x0,
            method="Powell",
            bounds=[(0.0, 1.0)] * len(S.SPACE),
            options=dict(maxfev=max_evals, xtol=1e-3, ftol=1e-4),
        )
        meta.setdefault("polish_rounds", []).append(
            dict(
                evaluations=len(ev.obj) - n0,
                seconds=round(time.time() - t0, 1),
                message=str(res.message),
                best=round(min(ev.obj), 4),
            )
        )
        meta["evaluations"] = len(ev.obj)
        print(f"polish: {len(ev.obj) - n0} evaluations, best {min(ev.obj):.3f}", flush=True)
        save(out, ev, meta)
    return finish(out, write=write)


def variant(params: pg.ActuatorParams, **changes) -> dict:
    """Figures of the best set with ``changes``: evidence for the pipe questions."""
    p = params.replace(**changes)
    rows = F.evaluate(F.run_paper(p), 0.5 * p.stroke_m)
    return dict(
        changes=changes,
        passed=sum(r["passed"] for r in rows),
        objective=round(F.objective(rows), 3),
        figures={r["key"]: r["simulated"] for r in rows},
    )


def pipe_evidence(params: pg.ActuatorParams) -> dict:
    """The tube's volume added to each dead volume (docs/model.md#modelling-choices), and no pipe at all."""
    v_tube = 0.25 * np.pi * params.tube_diameter_m**2 * params.tube_length_m
    return dict(
        tube_volume_m3=float(v_tube),
        with_tube_volume=variant(params, tube_volume_in_chamber=1.0),
        without_pipe=variant(params, tube_length_m=0.0),
    )


def finish(out: Path, write: bool = True) -> int:
    """Re-evaluate the archive's best set with the current code, write report and preset."""
    _need_archive(out)
    arc = np.load(out / "archive.npz")
    meta = json.loads((out / "meta.json").read_text())
    keys = [str(k) for k in arc["keys"]]
    if keys != [f.key for f in F.FIGURES] or [str(n) for n in arc["names"]] != list(S.NAMES):
        raise SystemExit("archive was made with other figures or parameters: rerun the calibration")
    u_best = arc["u"][int(np.argmin(arc["obj"]))]
    params, rows, obj = Evaluator().rows(u_best)
    trade = T.tradeoff(arc["dist"], keys)
    (out / "tradeoff.md").write_text(T.to_markdown(trade))
    print(T.to_markdown(trade))
    report = preset_io.calibration_report(
        rows, dict(meta, objective=round(obj, 4)), trade, dict(pipe_evidence=pipe_evidence(params))
    )
    (out / "report.json").write_text(json.dumps(report, indent=1))
    for r in rows:
        print(
            f"{r['key']:14s} {r['simulated']:12.4g}  target {r['target']:10.4g}  "
            f"{'PASS' if r['passed'] else 'fail'}  d={r['distance']:.2f}"
        )
    for name in ("with_tube_volume", "without_pipe"):
        e = report["pipe_evidence"][name]
        print(
            f"{name}: {e['passed']} passed, objective {e['objective']}, "
            f"p2 peak (h) {e['figures']['p2_peak_h'] / 1e6:.2f} MPa"
        )
    if write:
        print(f"wrote {preset_io.write_preset(params, report)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
