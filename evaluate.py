"""Benchmark agents on the fixed suite and compare them with the tuned PID.

    python evaluate.py                                  # the shipped position policy (if any) vs the PID
    python evaluate.py --env-id ServoPneumaticForce-v0  # the shipped force policy (if any) vs the PID
    python evaluate.py runs/ppo_pos                     # a run folder (model + normalizer)
    python evaluate.py --agents runs/ppo_pos/checkpoints/last.zip,pid --out results/cmp
    python evaluate.py --agents pid --env-id ServoPneumaticForce-v0

The suite (agents/suite.py): each reference kind of the env's generator, seeded and held
out, crossed with the nominal plant, the two corners of the randomization box and random
held-out plants. The PID always runs too: every score is also reported as a ratio to its
score on the same scenario. Writes report.md, summary.json, scenarios.{json,csv} and PNG
figures to --out; prints the Markdown tables.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from agents import cli

ENV_IDS = ("ServoPneumatic-v0", "ServoPneumaticForce-v0")


@dataclass
class Args:
    """Benchmark agents (pid, run folders, checkpoints) on the fixed suite."""

    agents: Optional[str] = None
    """comma-separated: pid, run/policy folders, checkpoint .zip files (default: the shipped policies of the --env-id task, position by default, + pid)"""
    env_id: Optional[str] = None
    """task (default: the agents' env id; ServoPneumatic-v0 for pid alone)"""
    out: str = "results/benchmark"
    """output folder for report.md, summary.json, CSV/JSON and figures"""
    n_per_kind: int = 2
    """references per kind (suite default 2; other values make a different suite)"""
    n_random_plants: int = 2
    """held-out random plants besides nominal, hard and light (suite default 2)"""
    n_steps: Optional[int] = None
    """control steps per scenario (default: the registered episode length)"""
    pid_gains: str = "agents/pid_gains.json"
    """tuned PID gains (written by python -m agents.tune_pid)"""
    figures: bool = True
    """write PNG figures"""
    progress_bar: bool = True
    """show a progress bar"""

    def __post_init__(self):
        if self.env_id is not None and self.env_id not in ENV_IDS:
            raise ValueError(f"--env-id {self.env_id!r}: valid {list(ENV_IDS)}")
        if self.n_per_kind < 1 or self.n_random_plants < 0:
            raise ValueError(f"--n-per-kind >= 1 and --n-random-plants >= 0 required, got {self.n_per_kind}, "
                             f"{self.n_random_plants}")
        if self.n_steps is not None and self.n_steps < 2:
            raise ValueError(f"--n-steps = {self.n_steps}: must be >= 2")


def stale_notes(env_id: str, gains_path: str, specs: list[str]) -> list[str]:
    """Warnings for gains or models fitted on other simulator sources than the current ones."""
    import json

    import yaml

    from agents.provenance import FINGERPRINT_KEY, simulator_fingerprint

    now, out = simulator_fingerprint(), []
    gp = Path(gains_path)
    fp = json.loads(gp.read_text()).get(env_id, {}).get(FINGERPRINT_KEY) if gp.exists() else None
    if fp != now:
        out.append(f"PID gains in {gp} were tuned on simulator {fp}, now {now}: re-run python -m agents.tune_pid")
    for s in specs:
        cfg = Path(s) / "config.yaml"
        if cfg.exists():
            fp = (yaml.safe_load(cfg.read_text()) or {}).get(FINGERPRINT_KEY)
            if fp != now:
                out.append(f"{s} was trained on simulator {fp}, now {now}")
    return out


def main(argv=None) -> dict:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and not argv[0].startswith("-"):  # `evaluate.py runs/x` == `--agents runs/x`
        argv = ["--agents", argv[0]] + argv[1:]
    args = cli.parse(Args, argv, description=__doc__)
    import gymnasium as gym

    from agents.benchmark import aggregate, markdown, run_benchmark, write_outputs
    from agents.loading import load_agent, shipped_policies
    from agents.suite import build_suite

    notes = []
    specs = [s for s in (args.agents.split(",") if args.agents else []) if s.strip()]
    if not specs:
        shipped = shipped_policies()
        specs = [str(p) for p in shipped]
        if not shipped:
            notes.append("no policy is shipped in agents/policies/ yet: benchmarking the PID alone")
            print(f"note: {notes[-1]}", file=sys.stderr)
    try:
        loaded = [load_agent(s.strip(), args.env_id) for s in specs if s.strip() != "pid"]
    except (FileNotFoundError, ValueError) as exc:
        raise SystemExit(f"evaluate.py: error: {exc}")
    if not args.agents:  # shipped policies: those of the requested task (position by default)
        task_id = args.env_id or "ServoPneumatic-v0"
        kept = [(n, e, a) for n, e, a in loaded if e == task_id]
        specs = [s for s, (n, e, a) in zip(specs, loaded) if e == task_id]
        loaded = kept
        if not loaded and shipped:
            notes.append(f"no policy for {task_id} is shipped in agents/policies/: benchmarking the PID alone")
            print(f"note: {notes[-1]}", file=sys.stderr)
    env_ids = {e for _, e, _ in loaded}
    if args.env_id:
        bad = [n for n, e, _ in loaded if e != args.env_id]
        if bad:
            raise SystemExit(f"evaluate.py: error: {bad} were trained on another task than --env-id {args.env_id}")
        env_id = args.env_id
    elif len(env_ids) > 1:
        raise SystemExit(f"evaluate.py: error: agents of different tasks {sorted(env_ids)}; evaluate them separately")
    else:
        env_id = env_ids.pop() if env_ids else "ServoPneumatic-v0"
    try:
        pid = load_agent("pid", env_id, args.pid_gains)
    except (FileNotFoundError, KeyError) as exc:
        raise SystemExit(f"evaluate.py: error: {exc}")
    for note in stale_notes(env_id, args.pid_gains, specs):
        notes.append(note)
        print(f"warning: {note}", file=sys.stderr)
    agents = [(pid[0], pid[2])] + [(n, a) for n, _, a in loaded]
    names = [n for n, _ in agents]
    if len(set(names)) != len(names):
        raise SystemExit(f"evaluate.py: error: duplicate agent names {names}")

    env = gym.make(env_id, randomize=False)
    dt_s, n_steps = float(env.unwrapped.control_dt_s), args.n_steps or env.spec.max_episode_steps
    env.close()
    task = "force" if "Force" in env_id else "position"
    scenarios = build_suite(env_id, args.n_per_kind, args.n_random_plants)
    result = run_benchmark(agents, env_id, scenarios, n_steps, dt_s, progress=args.progress_bar)
    result["aggregate"] = {n: aggregate(result["rows"][n], result["rows"]["pid"]) for n in names}
    out = Path(args.out)
    write_outputs(result, out, env_id, task, scenarios, "pid", notes)
    if args.figures:
        from agents.plots import write_figures

        write_figures(result, scenarios, task, dt_s, out)
    print(f"## Benchmark: {env_id}, {len(scenarios)} scenarios x {n_steps} steps\n")
    print(markdown(result, task, "pid"))
    print(f"\nwritten to {out}/ (summary.json, report.md, scenarios.csv, scenarios.json, figures)")
    return result


if __name__ == "__main__":
    main()
