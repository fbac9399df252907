"""Run the optimal-control oracle over a benchmark suite and store its scores (the frontier).

    pneumatic-gym frontier                                   # position task, suite v1, 2 processes
    pneumatic-gym frontier --env-id ServoPneumaticForce-v0
    pneumatic-gym frontier --suite rig                       # the rig-physics suite (evaluate.py --suite rig)
    pneumatic-gym frontier --scenarios step-0/nominal --n-steps 200 --out quick.json   # a quick look

Each scenario runs in its own process (``--workers``) through the benchmark's own rollout and
metrics, so the stored rows are what ``evaluate.py`` would compute for an agent with the
oracle's actions. Every finished scenario is saved in ``OUT.partial.json``; ``--resume``
continues from it after an interruption. The result (rows, settings, the command, its wall
time and machine) is written atomically to ``--out`` (default: the file evaluate.py reads,
pneumatic_gym/benchmark/frontiers/<env id>-<suite>.json).
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from pneumatic_gym import cli

SUITES = ("v1", "rig", "rig2")


@dataclass
class Args:
    """Run the oracle (MPPI on the true plant) on a benchmark suite; store its per-scenario scores."""

    env_id: str = "ServoPneumatic-v0"
    """task: ServoPneumatic-v0 or ServoPneumaticForce-v0"""
    suite: str = "v1"
    """the benchmark suite: v1 (pneumatic_gym/benchmark/suite.py), rig (suite v1's references on the rig plants: pneumatic_gym/benchmark/rig_suite.py) or rig2 (rig v1's plants with compliant end stops)"""
    out: str | None = None
    """JSON file to write (default: the package's stored frontier of this env and suite)"""
    workers: int = 2
    """processes, one scenario each at a time"""
    n_steps: int | None = None
    """control steps per scenario (default: the registered episode length)"""
    scenarios: str | None = None
    """only these scenario names, comma-separated (default: the whole suite)"""
    samples: int = 40
    """candidate sequences per control step"""
    horizon_steps: int = 50
    """control steps each candidate looks ahead"""
    knot_steps: int = 5
    """control steps between perturbation knots"""
    bang_steps: str | None = None
    """durations [control steps] of bang candidates, comma-separated (e.g. 5,15,30,50; default none)"""
    tail_steps: int = 0
    """control steps each candidate goes on with the cascade alone after its horizon (cost-to-go)"""
    update: str = "mppi"
    """plan update: mppi (weighted mean) or best (the lowest-cost candidate)"""
    replan_steps: int = 1
    """control steps between plans (in between, the last plan goes on): divides the cost"""
    base: str = "cascade"
    """warm start: cascade (residuals on the tuned cascade), cascade_rig (on the cascade tuned on the rig plants: the rig suites' strongest baseline) or none"""
    gap_cost: bool = False
    """force task: out of contact, cost the contact spring's force at the gap (a plan sees the way to the wall)"""
    seed: int = 0
    """sampling seed (scenario i uses seed + i)"""
    resume: bool = False
    """continue from OUT.partial.json"""
    merge: str | None = None
    """comma-separated frontier files of the same suite to merge into OUT: per scenario the row of
    the run with the lowest RMSE (each an achievable closed-loop run; the frontier is the best
    known), every run's settings and cost recorded"""
    bound_only: bool = False
    """only (re)compute the reach bound's rows of the position suite into an existing OUT"""

    def __post_init__(self):
        from pneumatic_gym.envs import ENV_IDS

        if self.env_id not in ENV_IDS:
            raise ValueError(f"--env-id {self.env_id!r}: valid {list(ENV_IDS)}")
        if self.suite not in SUITES:
            raise ValueError(f"--suite {self.suite!r}: valid {list(SUITES)}")
        if self.workers < 1:
            raise ValueError(f"--workers = {self.workers}: must be >= 1")
        if self.n_steps is not None and self.n_steps < 2:
            raise ValueError(f"--n-steps = {self.n_steps}: must be >= 2")
        self.oracle_settings()  # its own range checks

    def oracle_settings(self):
        from pneumatic_gym.control.oracle import OracleSettings

        err = 0.3 if "Force" in self.env_id else 1e-3  # 1 mm or 0.3 N costs 1 per step
        return OracleSettings(
            horizon_steps=self.horizon_steps,
            knot_steps=self.knot_steps,
            samples=self.samples,
            base=self.base,
            error_scale=err,
            tail_steps=self.tail_steps,
            update=self.update,
            bang_steps=tuple(int(k) for k in (self.bang_steps or "").split(",") if k.strip()),
            gap_cost=self.gap_cost,
            replan_steps=self.replan_steps,
        )


def suite_scenarios(env_id: str, suite: str) -> tuple[list, int]:
    """``(scenarios, version)`` of the named suite of ``env_id``."""
    if suite != "v1":
        from pneumatic_gym.benchmark.rig_suite import RIG_SUITES, build_rig_suite

        return build_rig_suite(env_id, suite=suite), RIG_SUITES[suite].version
    from pneumatic_gym.benchmark.suite import SUITE_VERSION, build_suite

    return build_suite(env_id), SUITE_VERSION


def _run_one(env_id: str, index: int, scenario, n_steps: int, settings, seed: int) -> tuple[int, dict, float]:
    """One scenario in a worker process: (index, metric row, wall seconds)."""
    import gymnasium as gym

    from pneumatic_gym.benchmark.rollout import rollout
    from pneumatic_gym.benchmark.scoring import score
    from pneumatic_gym.control.oracle import OracleAgent
    from pneumatic_gym.envs import control_dt_s, task_of

    t0 = time.perf_counter()
    env = gym.make(env_id, **scenario.episode.env_kwargs)
    try:
        agent = OracleAgent([env], settings, seeds=[seed + index], env_id=env_id)
        tr = rollout(agent, env_id, [scenario.episode], n_steps, envs=[env])
    finally:
        env.close()
    row = score(tr, [scenario], task_of(env_id), control_dt_s(env_id))[0]
    return index, row, time.perf_counter() - t0


def _bound(env_id: str, suite, n_steps: int) -> list[dict] | None:
    """The reach bound's per-scenario rows (position task only; None for force)."""
    from pneumatic_gym.benchmark.reach_bound import bound_rows
    from pneumatic_gym.envs import control_dt_s, task_of

    return bound_rows(suite, n_steps, control_dt_s(env_id)) if task_of(env_id) == "position" else None


def oracle_label(settings) -> str:
    """One line saying what the oracle of ``settings`` did."""
    extra = [f"then {settings.tail_steps} steps of cascade alone"] if settings.tail_steps else []
    extra += [f"bang candidates of {','.join(map(str, settings.bang_steps))} steps"] if settings.bang_steps else []
    extra += ["out of contact the spring's force at the gap costed"] if settings.gap_cost else []
    extra += [f"a new plan every {settings.replan_steps} control steps"] if settings.replan_steps > 1 else []
    update = "the best candidate" if settings.update == "best" else "the cost-weighted mean (MPPI)"
    return (
        f"receding-horizon sampling oracle on the true plant, state and reference: {settings.samples} candidates x "
        f"{settings.horizon_steps} steps per control step"
        + "".join(f", {e}" for e in extra)
        + f", residuals on the {settings.base}" * (settings.base != "none")
        + f", applying {update}"
    )


def _portable(cmd: str) -> str:
    """A stored command without this machine's folders: --out by its file name."""
    import re

    return re.sub(r"--out (\S+)", lambda m: "--out " + Path(m.group(1)).name, cmd)


def merge_runs(paths: list[Path], suite) -> dict:
    """One frontier from several oracle runs of ``suite`` (each may cover a subset): per scenario
    the row of lowest RMSE, tagged ``oracle_run`` (its index in ``runs``); a scenario no run
    covers is an error."""
    import math

    recs = [json.loads(p.read_text()) for p in paths]
    if len({(r["env_id"], r["suite"], r["n_steps"]) for r in recs}) != 1:
        raise SystemExit(f"frontier: error: --merge {[str(p) for p in paths]}: not the same env, suite and length")
    best: dict[str, dict] = {}
    for k, rec in enumerate(recs):
        for row in rec["rows"]:
            old = best.get(row["scenario"])
            if old is None or row["rmse"] < old["rmse"]:
                best[row["scenario"]] = {**row, "oracle_run": k}
    missing = [sc.name for sc in suite if sc.name not in best]
    if missing:
        raise SystemExit(f"frontier: error: --merge: no run covers {missing}")
    first = recs[0]
    runs = [
        {
            k: r[k]
            for k in ("label", "settings", "command", "created", "machine", "workers", "wall_seconds", "cpu_seconds")
        }
        | {"scenarios": [row["scenario"] for row in r["rows"]], "source": p.name, "command": _portable(r["command"])}
        | {k: r[k] for k in ("note",) if k in r}  # what a run's provenance needs said (an interruption)
        for r, p in zip(recs, paths)
    ]
    return {
        **{k: first[k] for k in ("env_id", "suite", "suite_version", "n_steps", "agent", "simulator_fingerprint")},
        "label": "Oracle, per scenario the best of " + "; ".join(f"run {k}: {r['label']}" for k, r in enumerate(recs)),
        "command": " && ".join(_portable(r["command"]) for r in recs)
        + " && pneumatic-gym frontier"
        + f" --env-id {first['env_id']}" * (first["env_id"] != "ServoPneumatic-v0")
        + f" --suite {first['suite']}" * (first["suite"] != "v1")
        + " --merge "
        + ",".join(p.name for p in paths),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "machine": first["machine"],
        "workers": first["workers"],
        "wall_seconds": math.fsum(r["wall_seconds"] for r in recs),
        "cpu_seconds": math.fsum(r["cpu_seconds"] for r in recs),
        "runs": runs,
        "rows": [best[sc.name] for sc in suite],
    }


def machine() -> str:
    """CPU model and core count, in one line."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def main(argv=None) -> dict:
    from pneumatic_gym.atomic import atomic_write_text
    from pneumatic_gym.benchmark.frontier import frontier_path
    from pneumatic_gym.benchmark.report import dump_json
    from pneumatic_gym.envs import MAX_EPISODE_STEPS
    from pneumatic_gym.provenance import simulator_fingerprint

    argv = list(sys.argv[1:] if argv is None else argv)
    args = cli.parse(Args, argv, description=__doc__)
    settings = args.oracle_settings()
    n_steps = args.n_steps or MAX_EPISODE_STEPS
    suite, suite_version = suite_scenarios(args.env_id, args.suite)
    if args.scenarios:
        wanted = [n.strip() for n in args.scenarios.split(",") if n.strip()]
        known = {s.name for s in suite}
        bad = [n for n in wanted if n not in known]
        if bad:
            raise SystemExit(f"frontier: error: --scenarios {bad}: not in suite {args.suite} of {args.env_id}")
        suite = [s for s in suite if s.name in wanted]
    out = Path(args.out) if args.out else frontier_path(args.env_id, args.suite)
    if args.merge:
        rec = merge_runs([Path(m.strip()) for m in args.merge.split(",") if m.strip()], suite)
        rec["reach_bound_rows"] = _bound(args.env_id, suite, rec["n_steps"])
        atomic_write_text(out, dump_json(rec))
        print(f"frontier: {len(rec['runs'])} runs merged into {out}", file=sys.stderr)
        return rec
    if args.bound_only:
        if not out.exists():
            raise SystemExit(f"frontier: error: --bound-only: {out} does not exist (run the oracle first)")
        rec = json.loads(out.read_text())
        rec["reach_bound_rows"] = _bound(args.env_id, suite, rec["n_steps"])
        atomic_write_text(out, dump_json(rec))
        print(f"frontier: reach bound rows written to {out}", file=sys.stderr)
        return rec
    partial = out.with_name(out.name + ".partial.json")
    done: dict[int, tuple[dict, float]] = {}
    if args.resume and partial.exists():
        rec = json.loads(partial.read_text())
        # compared as stored: JSON has no tuples (bang_steps)
        same = rec.get("settings") == json.loads(json.dumps(settings.to_dict())) and rec.get("n_steps") == n_steps
        if not same or rec.get("scenarios") != [sc.name for sc in suite]:
            raise SystemExit(
                f"frontier: error: {partial} was made with other settings or scenarios; remove it or match them"
            )
        done = {int(k): (v["row"], v["wall_s"]) for k, v in rec["done"].items()}
    elif partial.exists():
        raise SystemExit(f"frontier: error: {partial} exists (an interrupted run): add --resume or remove it")
    out.parent.mkdir(parents=True, exist_ok=True)
    todo = [i for i in range(len(suite)) if i not in done]
    print(
        f"frontier: {len(todo)} of {len(suite)} scenarios x {n_steps} steps on {args.workers} processes",
        file=sys.stderr,
    )
    t0 = time.perf_counter()
    failed: list[str] = []
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futs = {pool.submit(_run_one, args.env_id, i, suite[i], n_steps, settings, args.seed): i for i in todo}
        for f in as_completed(futs):
            i = futs[f]
            try:
                _, row, wall = f.result()
            except Exception as exc:  # noqa: BLE001  (a failed scenario is reported, the others go on)
                failed.append(f"{suite[i].name}: {type(exc).__name__}: {exc}")
                continue
            done[i] = (row, wall)
            print(f"  {suite[i].name}: rmse {row['rmse']:.4g}, itae {row['itae']:.4g} ({wall:.0f} s)", file=sys.stderr)
            rec = {
                "scenarios": [sc.name for sc in suite],
                "settings": settings.to_dict(),
                "n_steps": n_steps,
                "done": {str(k): {"row": r, "wall_s": w} for k, (r, w) in done.items()},
            }
            atomic_write_text(partial, dump_json(rec))
    if failed:
        raise SystemExit(
            f"frontier: error: {len(failed)} of {len(suite)} scenarios failed ({'; '.join(failed)}); "
            f"the others are kept in {partial}: rerun with --resume"
        )
    cmd = "pneumatic-gym frontier " + " ".join(argv)
    result = {
        "env_id": args.env_id,
        "suite": args.suite,
        "suite_version": suite_version,
        "n_steps": n_steps,
        "agent": "oracle",
        "label": oracle_label(settings),
        "settings": settings.to_dict(),
        "seed": args.seed,
        "command": cmd.strip(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "machine": machine(),
        "workers": args.workers,
        "wall_seconds": time.perf_counter() - t0,
        "cpu_seconds": sum(w for _, w in done.values()),
        "simulator_fingerprint": simulator_fingerprint(),
        "rows": [done[i][0] for i in range(len(suite))],
        "reach_bound_rows": _bound(args.env_id, suite, n_steps),
    }
    atomic_write_text(out, dump_json(result))
    partial.unlink(missing_ok=True)
    print(f"frontier: written to {out} ({result['wall_seconds']:.0f} s wall)", file=sys.stderr)
    return result


if __name__ == "__main__":
    main()
