"""Benchmark agents on the fixed suite against the classical baselines.

    python evaluate.py                                  # every tuned baseline + the shipped position policy
    python evaluate.py --env-id ServoPneumaticForce-v0  # the same for the force task
    python evaluate.py runs/ppo_pos                     # a run folder (model + normalizer) vs the PID
    python evaluate.py --agents runs/ppo_pos/checkpoints/last.zip,cascade --out results/cmp
    python evaluate.py --agents my_sb3.zip --env-id ServoPneumatic-v0 --vecnormalize my_vecnormalize.pkl
    python evaluate.py --grid load_mass_kg=0:5:11 --grid coulomb_friction_n=x0.5:x3:6 --agents pid,cascade --ray
    python evaluate.py --nominal-params runs/ident/params.json --agents runs/ident_ppo,cascade   # on an identified plant
    python evaluate.py --suite rig                      # the rig-physics suite and every agent's sim-to-real gap (rig / v1)

The suite (pneumatic_gym/benchmark/suite.py): each reference kind of the env's generator, seeded and held
out, crossed with the nominal plant, the two corners of the randomization box and random
held-out plants (around the paper preset, or the plant of --nominal-params). The PID always runs (first): every score is also reported as a ratio to
its score on the same scenario, and to the strongest classical baseline's (the baseline
with the lowest mean ITAE). Writes report.md, summary.json, scenarios.{json,csv} and PNG
figures to --out; prints the headline, per-plant and per-kind tables. With --grid it writes a
robustness map instead (pneumatic_gym/benchmark/robustness_map.py): every agent on every cell of a grid over one
or two plant parameters, in parallel with --ray.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from pneumatic_gym import cli
from pneumatic_gym.runs import OutputFolderError, StagedOutput

DEFAULT_ENV_ID = "ServoPneumatic-v0"


@dataclass
class Args:
    """Benchmark agents (classical baselines, run folders, checkpoints, SB3 zips) on the fixed suite."""

    agents: str | None = None
    """comma-separated: baseline names (pid, cascade, ...), run/policy folders, model .zip files (default: every baseline tuned for the task + the shipped policies of the --env-id task); the PID always runs"""
    env_id: str | None = None
    """task: ServoPneumatic-v0 or ServoPneumaticForce-v0 (default: the agents' env id, else ServoPneumatic-v0); required for a .zip trained outside train.py"""
    out: str = "results/benchmark"
    """output folder for report.md, summary.json, CSV/JSON and figures"""
    n_per_kind: int = 2
    """references per kind (suite default 2; other values make a different suite)"""
    n_random_plants: int = 2
    """held-out random plants besides nominal, hard and light (suite default 2)"""
    n_steps: int | None = None
    """control steps per scenario (default: the registered episode length)"""
    gains_dir: str | None = None
    """folder of the baselines' tuned gains, <name>.json, written by pneumatic-gym tune (default: the gains shipped with the package)"""
    vecnormalize: str | None = None
    """VecNormalize pickle of the one .zip in --agents (for a model trained outside train.py)"""
    figures: bool = True
    """write PNG figures"""
    progress_bar: bool = True
    """show a progress bar"""
    grid: tuple[str, ...] = ()
    """robustness map axis over an ActuatorParams field: field=a:b:n (SI) or field=xA:xB:n (multiples of the nominal); one or two axes; writes robustness.{json,csv} and heatmaps instead of the suite report"""
    ray: bool = False
    """evaluate the robustness map's cells as Ray tasks on an embedded local Ray instance (pip install pneumatic_gym[ray])"""
    address: str | None = None
    """Ray cluster for the robustness map (auto, or HEAD:6379 of ray start --head); implies --ray"""
    workers: int | None = None
    """CPUs of the local Ray instance (default: all cores)"""
    overwrite: bool = False
    """replace the results already in --out (they stay until this run's are complete)"""
    frontier: bool = True
    """show the oracle's stored scores (pneumatic_gym/benchmark/frontiers/, made by pneumatic-gym frontier) and the reach bound: the frontier table and every ratio to the oracle"""
    suite: str = "v1"
    """v1 (the benchmark), rig (rig suite v1: suite v1's references on plants with the rig physics on, pneumatic_gym/benchmark/rig_suite.py) or rig2 (rig suite v2: rig v1's plants with compliant end stops); the agents keep their models and gains; a rig suite also runs suite v1 and adds the sim-to-real table, every agent's rig / v1 RMSE and ITAE"""
    nominal_params: str | None = None
    """ActuatorParams JSON (e.g. DIR/params.json of python -m pneumatic_gym.identify fit) as the suite's nominal plant: every plant of the suite is built around it and the baselines take it as their model (a residual policy's baseline keeps the nominal it was trained around); warns for gains and policies tuned on another nominal (default: the paper preset)"""

    def __post_init__(self):
        from pneumatic_gym.envs import ENV_IDS

        if len(self.grid) > 2:
            raise ValueError(f"--grid given {len(self.grid)} times: a robustness map has one or two axes")
        if (self.ray or self.address or self.workers) and not self.grid:
            raise ValueError("--ray, --address and --workers parallelize a robustness map: add --grid field=a:b:n")
        if self.workers is not None and self.workers < 1:
            raise ValueError(f"--workers = {self.workers}: must be >= 1")
        if self.nominal_params is not None and self.grid:
            raise ValueError(
                "--nominal-params and --grid: the robustness map is built around the paper preset; leave one out"
            )

        from pneumatic_gym.benchmark.rig_suite import RIG_SUITES

        if self.suite not in ("v1", *RIG_SUITES):
            raise ValueError(f"--suite {self.suite!r}: valid {', '.join(('v1', *RIG_SUITES))}")
        if self.suite != "v1" and (self.grid or self.nominal_params is not None):
            raise ValueError(
                f"--suite {self.suite} builds its plants around its own rig preset: leave out --grid and --nominal-params"
            )
        if self.env_id is not None and self.env_id not in ENV_IDS:
            raise ValueError(f"--env-id {self.env_id!r}: valid {list(ENV_IDS)}")
        if self.n_per_kind < 1 or self.n_random_plants < 0:
            raise ValueError(
                f"--n-per-kind >= 1 and --n-random-plants >= 0 required, got {self.n_per_kind}, {self.n_random_plants}"
            )
        if self.n_steps is not None and self.n_steps < 2:
            raise ValueError(f"--n-steps = {self.n_steps}: must be >= 2")


def stale_notes(env_id: str, gains_dir: str | Path | None, baselines: list[str], policies: list) -> list[str]:
    """Warnings for gains or models fitted on another simulator behaviour than the current one:
    every baseline's gains entry of ``env_id`` and every policy's config.yaml (``Loaded``)."""
    import yaml

    from pneumatic_gym.control.baselines import get
    from pneumatic_gym.provenance import FINGERPRINT_KEY, simulator_fingerprint

    now, out = simulator_fingerprint(), []
    for name in baselines:
        b = get(name)
        fp = b.entry(env_id, gains_dir).get(FINGERPRINT_KEY)
        if fp != now:
            out.append(
                f"{name} gains in {b.gains_path(gains_dir)} were tuned on simulator {fp}, now {now}: "
                f"re-run {b.tune_command()}"
            )
    for p in policies:
        if p.config is None:
            out.append(f"{p.name}: no config.yaml beside the model, so its simulator fingerprint is unknown")
            continue
        cfg = yaml.safe_load(p.config.read_text()) or {}
        fp = cfg.get(FINGERPRINT_KEY)
        if fp != now:
            out.append(f"{p.name} ({p.config.parent}) was trained on simulator {fp}, now {now}")
        res = (cfg.get("hyperparams") or {}).get("residual")
        if res:  # the baseline under a residual policy must still act as it did in training
            from pneumatic_gym.rl.residual import base_fingerprint

            was, base_now = res.get("base_fingerprint"), base_fingerprint(p.env_id, res["base"], res["gains"])
            if was != base_now:
                out.append(
                    f"{p.name}: its base controller {res['base']} now acts differently (behaviour "
                    f"{base_now}, trained on {was}): retrain it or restore the baseline's code"
                )
    return out


def plant_notes(
    env_id: str,
    gains_dir: str | Path | None,
    baselines: list[str],
    policies: list,
    nominal,
    source: str,
    own_nominal: bool = False,
) -> list[str]:
    """Warnings for gains and policies tuned around another nominal plant than the suite's
    (``nominal``, named ``source``): each baseline's gains entry (``training_set.env_kwargs``) and
    each policy's config.yaml (``hyperparams.env_kwargs``) record the nominal they were fitted on
    (none recorded: the paper preset). ``own_nominal`` (no --nominal-params): each baseline runs on
    its own nominal (a rig-trained one on the rig preset), so its gains are checked against that.
    Also notes a policy trained with other randomization ranges than the suite's (the default ones)."""
    import yaml

    from pneumatic_gym.control.baselines import get
    from pneumatic_gym.envs.randomization import RandomizationRanges, ranges_from_dict
    from pneumatic_gym.provenance import describe_nominal, nominal_of, same_nominal

    out = []
    for name in baselines:
        b = get(name)
        tuned = nominal_of((b.entry(env_id, gains_dir).get("training_set") or {}).get("env_kwargs"))
        model = (b.nominal() or nominal_of(None)) if own_nominal else nominal
        if not same_nominal(tuned, model):
            out.append(
                f"{name} gains ({b.gains_path(gains_dir)}) were tuned on plants around {describe_nominal(tuned)}, "
                f"the suite is built around {describe_nominal(nominal, source)}: the {name} runs with that plant "
                "as its model but with gains tuned for another one"
            )
    for p in policies:
        if p.config is None:
            continue  # stale_notes says the provenance is unknown
        hp = (yaml.safe_load(p.config.read_text()) or {}).get("hyperparams") or {}
        kw = hp.get("env_kwargs") or {}
        trained = nominal_of(kw)
        if not same_nominal(trained, nominal):
            out.append(
                f"{p.name} was trained on plants around {describe_nominal(trained)}, the suite is built around "
                f"{describe_nominal(nominal, source)}: retrain it with train.py --nominal-params for this plant"
            )
        if kw.get("ranges") is not None and ranges_from_dict(kw["ranges"], str(p.config)) != RandomizationRanges():
            out.append(
                f"{p.name} was trained with its own randomization ranges (config env_kwargs.ranges); the suite's "
                "hard, light and random plants come from the default ranges"
            )
    return out


def v1_reference(baseline_names: list[str]) -> list[str]:
    """The baselines suite v1's strongest baseline is chosen from: those tuned on its own training
    distribution (v1), so that adding a rig-trained baseline's row never moves suite v1's reference;
    the rig suite chooses from every baseline."""
    from pneumatic_gym.control.baselines import get

    return [n for n in baseline_names if get(n).plant == "v1"]


def _split_specs(args: Args) -> tuple[list[str], list[str]]:
    """(baseline names, policy specs) of --agents, in the given order."""
    from pneumatic_gym.control.baselines import BASELINES

    specs = [s.strip() for s in (args.agents or "").split(",") if s.strip()]
    return [s for s in specs if s in BASELINES], [s for s in specs if s not in BASELINES]


def _load_policies(args: Args, specs: list[str], notes: list[str]) -> list:
    from pneumatic_gym.rl.loading import load_agent

    zips = [s for s in specs if Path(s).suffix == ".zip"]
    if args.vecnormalize is not None and len(zips) != 1:
        raise ValueError(f"--vecnormalize is the normalizer of one .zip in --agents; got {len(zips)} .zip files")
    loaded = [load_agent(s, args.env_id, vecnormalize=args.vecnormalize if s in zips else None) for s in specs]
    for p in loaded:
        if p.config is None and getattr(p.agent, "norm", None) is None:
            notes.append(f"{p.name}: no VecNormalize statistics (--vecnormalize): it sees raw observations")
    return loaded


def _select(args: Args, notes: list[str]) -> tuple[str, list[str], list]:
    """(env id, baseline names with the PID first, loaded policies) from the arguments (a
    residual policy's baseline is built for the nominal its run was trained around)."""
    from pneumatic_gym.control.baselines import available
    from pneumatic_gym.rl.loading import load_agent, shipped_policies

    baselines, specs = _split_specs(args)
    if args.agents:
        policies = _load_policies(args, specs, notes)
    else:  # the shipped policies of the requested task and every tuned baseline
        env_id = args.env_id or DEFAULT_ENV_ID
        shipped = shipped_policies()
        policies = [p for p in (load_agent(str(s)) for s in shipped) if p.env_id == env_id]
        if not policies:
            where = "" if not shipped else f" for {env_id}"
            notes.append(f"no policy{where} is shipped in agents/policies/: benchmarking the baselines alone")
        baselines = [b.name for b in available(env_id, args.gains_dir)]
    env_ids = {p.env_id for p in policies}
    if args.env_id:
        bad = [p.name for p in policies if p.env_id != args.env_id]
        if bad:
            raise ValueError(f"{bad} were trained on another task than --env-id {args.env_id}")
        env_id = args.env_id
    elif len(env_ids) > 1:
        raise ValueError(f"agents of different tasks {sorted(env_ids)}; evaluate them separately")
    else:
        env_id = env_ids.pop() if env_ids else DEFAULT_ENV_ID
    baselines = ["pid"] + [b for b in dict.fromkeys(baselines) if b != "pid"]
    return env_id, baselines, policies


def _policy_specs(args: Args, env_id: str) -> list[str]:
    """What a worker process loads each policy from: the --agents entries, else the shipped
    folders; absolute, so a worker with another working directory finds them."""
    from pneumatic_gym.rl.loading import load_agent, shipped_policies

    specs = (
        _split_specs(args)[1]
        if args.agents
        else [str(s) for s in shipped_policies() if load_agent(str(s)).env_id == env_id]
    )
    return [str(Path(s).resolve()) for s in specs]


ROBUSTNESS_OUT = "results/robustness"
"""--out of a robustness map when --out is left at the suite report's default."""
SUITE_FILES = ("summary.json", "report.md", "scenarios.csv", "scenarios.json")
ROBUSTNESS_FILES = ("robustness.json", "robustness.csv")


def out_folder(args: Args) -> Path:
    """Where the results go (a robustness map defaults to its own folder)."""
    return Path(ROBUSTNESS_OUT if args.grid and args.out == Args.out else args.out)


def _robustness(
    args: Args, env_id: str, agents: list, baseline_names: list[str], notes: list[str], staged: StagedOutput
) -> dict:
    """--grid: every agent on every cell of the grid (pneumatic_gym/benchmark/robustness_map.py)."""
    from pneumatic_gym.benchmark import robustness_map
    from pneumatic_gym.ray_backend import Engine, RayMissingError
    from pneumatic_gym.rl.loading import load_agent

    try:
        nominal = robustness_map.nominal_params(env_id)
        axes = [robustness_map.parse_axis(g, nominal) for g in args.grid]
        if len({a.field for a in axes}) < len(axes):
            raise ValueError(f"--grid {args.grid[0]!r} and {args.grid[1]!r}: the same field twice")
        robustness_map.grid_cells(axes, nominal)  # every cell a valid plant, before any agent runs
        engine = Engine(use_ray=args.ray, address=args.address, workers=args.workers)
    except (ValueError, RayMissingError) as exc:
        raise SystemExit(f"evaluate.py: error: {exc}") from None
    specs = baseline_names + _policy_specs(args, env_id)
    vn = {
        s: str(Path(args.vecnormalize).resolve()) if args.vecnormalize else None
        for s in specs
        if Path(s).suffix == ".zip"
    }
    entries = [
        {"name": a.name, "spec": s, "env_id": env_id, "gains_dir": args.gains_dir, "vecnormalize": vn.get(s)}
        for a, s in zip(agents, specs)
    ]
    n_cells = len(robustness_map.cells(axes))
    print(f"robustness map: {len(entries)} agents x {n_cells} cells on {engine.describe()}", file=sys.stderr)
    result = robustness_map.run_map(
        entries,
        env_id,
        axes,
        engine,
        args.n_per_kind,
        args.n_steps,
        preload=None if engine.use_ray else {s: a.agent for a, s in zip(agents, specs)},
        loader=load_agent,
    )
    result["notes"] = notes
    _write(staged, ROBUSTNESS_FILES, lambda d: robustness_map.write_outputs(result, d, figures=args.figures))
    print(robustness_map.markdown(result))
    print(
        f"\n{result['n_cells']} evaluations in {result['wall_seconds']:.1f} s on {result['engine']}; "
        f"written to {staged.out}/ (robustness.json, robustness.csv, robustness_*.png)"
    )
    if result["errors"]:  # a partial map is kept, but the command failed: say which cells are missing
        for line in result["errors"]:
            print(f"error: {line}", file=sys.stderr)
        raise SystemExit(
            f"evaluate.py: error: {len(result['errors'])} of {result['n_cells']} evaluations failed (listed above); "
            "their cells are null in robustness.json and the agents' means are left out of the table"
        )
    return result


def _add_frontier(
    result, kinds, labels, env_id, scenarios, n_steps, suite_nominal, notes, suite="v1", version=None
) -> dict | None:
    """The stored oracle rows of this exact suite (``suite``, at ``version``) as the agent
    ``oracle`` (kind "frontier"), with the reach bound's rows; None (and a note) where the suite
    has no stored frontier."""
    from pneumatic_gym.benchmark.frontier import ORACLE, load_frontier
    from pneumatic_gym.benchmark.scoring import FRONTIER_KIND

    rec: dict | None = None
    why: str | None = "the suite is built around --nominal-params: the stored oracle frontier is the paper preset's"
    if suite_nominal is None:
        rec, why = load_frontier(env_id, [s.name for s in scenarios], n_steps, suite, suite_version=version)
    if rec is None:
        print(f"note: {why}", file=sys.stderr)
        notes.append(str(why))
        return None
    result["rows"][ORACLE] = rec["rows"]
    kinds[ORACLE], labels[ORACLE] = FRONTIER_KIND, rec["label"]
    hours = rec["cpu_seconds"] / 3600
    return {
        "oracle": ORACLE,
        "label": rec["label"] + ".",
        "source": f"pneumatic_gym/benchmark/frontiers/{rec['env_id']}-{rec['suite']}.json",
        "command": rec["command"],
        "cost": f"{hours:.1f} CPU hours on {rec['machine']}, {rec['wall_seconds'] / 60:.0f} min wall on {rec['workers']} processes",
        "bound_rows": rec.get("reach_bound_rows"),
    }


def _write(staged: StagedOutput, expected: tuple[str, ...], write) -> None:
    """``write(folder)`` into the staging folder, then publish it; a failed write exits non-zero
    saying where the partial results are and what is missing (the old --out is untouched)."""
    try:
        write(staged.path)
        staged.publish()
    except OSError as exc:  # the message names the partial files' folder: it stays
        staged.keep()
        raise SystemExit(f"evaluate.py: error: {staged.failure_message(exc, expected)}") from None
    except OutputFolderError as exc:  # another run published first: this run's complete results stay
        staged.keep()
        raise SystemExit(f"evaluate.py: error: {exc}") from None


def main(argv=None) -> dict:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and not argv[0].startswith("-"):  # `evaluate.py runs/x` == `--agents runs/x`
        argv = ["--agents", argv[0]] + argv[1:]
    args = cli.parse(Args, argv, description=__doc__)
    try:  # before any expensive work: a file, a read-only or a full destination fails now
        staged = StagedOutput(out_folder(args), args.overwrite)
    except OutputFolderError as exc:
        raise SystemExit(f"evaluate.py: error: {exc}") from None
    try:
        return _evaluate(args, staged)
    finally:
        staged.discard()  # no-op once published; a failure before writing leaves nothing behind


def _evaluate(args: Args, staged: StagedOutput) -> dict:
    from pneumatic_gym import ActuatorParams
    from pneumatic_gym.benchmark.report import markdown, write_outputs
    from pneumatic_gym.benchmark.scoring import run_benchmark, summarize
    from pneumatic_gym.benchmark.suite import build_suite
    from pneumatic_gym.envs import MAX_EPISODE_STEPS, control_dt_s, task_of
    from pneumatic_gym.provenance import describe_nominal
    from pneumatic_gym.rl.loading import load_baseline

    notes: list[str] = []
    nominal, source = ActuatorParams.paper(), "paper"
    if args.nominal_params is not None:
        source = args.nominal_params
        try:
            nominal = ActuatorParams.load(args.nominal_params)
        except FileNotFoundError:
            raise SystemExit(f"evaluate.py: error: --nominal-params {source!r}: no such file") from None
        except (TypeError, ValueError) as exc:
            raise SystemExit(f"evaluate.py: error: --nominal-params {source!r}: {exc}") from None
    suite_nominal = None if args.nominal_params is None else nominal  # None: exactly the default suite and agents
    try:
        env_id, baseline_names, policies = _select(args, notes)
        baselines = [load_baseline(b, env_id, args.gains_dir, suite_nominal) for b in baseline_names]
        stale = stale_notes(env_id, args.gains_dir, baseline_names, policies)
        stale += plant_notes(env_id, args.gains_dir, baseline_names, policies, nominal, source, suite_nominal is None)
    except (FileNotFoundError, KeyError, ValueError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        raise SystemExit(f"evaluate.py: error: {msg}") from None
    for level, lines in (("note", notes), ("warning", stale)):
        for line in lines:
            print(f"{level}: {line}", file=sys.stderr)
    notes += stale
    agents = baselines + policies
    names = [a.name for a in agents]
    if len(set(names)) != len(names):
        raise SystemExit(f"evaluate.py: error: duplicate agent names {names}")

    if args.grid:
        return _robustness(args, env_id, agents, baseline_names, notes, staged)
    dt_s = control_dt_s(env_id)
    n_steps = args.n_steps or MAX_EPISODE_STEPS
    task = task_of(env_id)
    scenarios = build_suite(env_id, args.n_per_kind, args.n_random_plants, suite_nominal)
    result = run_benchmark(
        [(a.name, a.agent) for a in agents], env_id, scenarios, n_steps, dt_s, progress=args.progress_bar
    )
    kinds, labels = {a.name: a.kind for a in agents}, {a.name: a.label for a in agents}
    if args.frontier:
        result["frontier"] = _add_frontier(result, kinds, labels, env_id, scenarios, n_steps, suite_nominal, notes)
    result["aggregate"], best = summarize(result["rows"], kinds, labels, reference=v1_reference(baseline_names))
    result["strongest_baseline"] = best
    plant = describe_nominal(nominal, None if args.nominal_params is None else source)
    header = f"## Benchmark: {env_id}, {len(scenarios)} scenarios x {n_steps} steps\n\nNominal plant: {plant}."
    nominal_info = {"source": source, "description": plant, "params": nominal.to_dict()}
    rig = (
        _rig(args, result, [(a.name, a.agent) for a in agents], env_id, n_steps, dt_s, notes)
        if args.suite != "v1"
        else None
    )
    if rig is not None:
        scenarios, header, nominal_info = rig["scenarios"], rig["header"], rig["nominal"]
        best = result["strongest_baseline"]

    def write(folder: Path) -> None:
        write_outputs(result, folder, env_id, task, scenarios, best, notes, header, nominal_info)
        if rig is not None:
            _write_rig(folder, rig)
        if args.figures:
            from pneumatic_gym.benchmark.plots import write_figures

            write_figures(result, scenarios, task, dt_s, folder)

    _write(staged, SUITE_FILES, write)
    print(f"{header}\n")
    print(markdown(result, task, best))
    if rig is not None:
        print(f"\n{rig['table']}")
    print(f"\nwritten to {staged.out}/ (summary.json, report.md, scenarios.csv, scenarios.json, figures)")
    return result


def _rig(args: Args, result: dict, agents: list, env_id: str, n_steps: int, dt_s: float, notes: list[str]) -> dict:
    """--suite rig or rig2: ``result`` (suite v1, already run) becomes the rig suite's, in place;
    returns the rig scenarios, header, nominal record and the sim-to-real gap against the v1 run."""
    from pneumatic_gym import ActuatorParams
    from pneumatic_gym.benchmark.rig_suite import RIG_SUITES, build_rig_suite, sim_to_real, sim_to_real_table
    from pneumatic_gym.benchmark.scoring import run_benchmark, summarize
    from pneumatic_gym.envs import task_of

    v1_rows, v1 = result["rows"], {"aggregate": result["aggregate"], "strongest_baseline": result["strongest_baseline"]}
    d = RIG_SUITES[args.suite]
    scenarios = build_rig_suite(env_id, args.n_per_kind, args.n_random_plants, args.suite)
    rig = run_benchmark(agents, env_id, scenarios, n_steps, dt_s, progress=args.progress_bar)
    kinds = {n: result["aggregate"][n]["kind"] for n, _ in agents}
    labels = {n: result["aggregate"][n]["label"] for n, _ in agents}
    result.update(rig)
    result["frontier"] = None
    if args.frontier:  # the rig suite's own stored oracle (pneumatic-gym frontier --suite rig)
        result["frontier"] = _add_frontier(
            result, kinds, labels, env_id, scenarios, n_steps, None, notes, d.name, d.version
        )
    result["aggregate"], result["strongest_baseline"] = summarize(result["rows"], kinds, labels)
    gap = sim_to_real(result["rows"], v1_rows)
    head = (
        f"## Rig-physics benchmark (rig suite v{d.version}): {env_id}, {len(scenarios)} scenarios x "
        f"{n_steps} steps\n\nPlants around {d.description} (docs/results.md#rig-suite); the agents keep the "
        "models and gains they were designed with."
    )
    params = ActuatorParams.preset(d.preset)
    nominal = {"source": d.preset, "description": d.description, "params": params.to_dict()}
    return {
        "scenarios": scenarios,
        "header": head,
        "nominal": nominal,
        "gap": gap,
        "table": sim_to_real_table(gap, task_of(env_id), d.version),
        "version": d.version,
        "suite": d.name,
        "v1": v1,
    }


def _write_rig(folder: Path, rig: dict) -> None:
    """The rig run's additions: summary.json names the suite and carries the gap and suite v1's
    aggregate (``suite_v1``), report.md the gap's table."""
    import json

    from pneumatic_gym.atomic import atomic_write_text
    from pneumatic_gym.benchmark.report import dump_json

    summary = json.loads((folder / "summary.json").read_text())
    # suite v1's own aggregate of the same run (every metric, v1's reference), beside the rig's
    summary.update(suite=rig["suite"], suite_version=rig["version"], sim_to_real=rig["gap"], suite_v1=rig["v1"])
    atomic_write_text(folder / "summary.json", dump_json(summary))
    report = (folder / "report.md").read_text()
    atomic_write_text(folder / "report.md", report + "\n" + rig["table"] + "\n")


if __name__ == "__main__":
    main()
