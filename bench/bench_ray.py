"""Speed-up of the Ray engine with 1 and 2 workers on this machine, and its per-task overhead.

Measures, in one run: a robustness map (``evaluate.py --grid``'s code: every controller on
every cell) and a seed sweep (``train.py --seeds``'s code: a PPO run per seed), each in this
process (the path without Ray), on a local Ray instance with 1 CPU and with 2 CPUs (one task
per CPU); the speed-up is the 1-worker time over the 2-worker time. Ray's start-up and
the workers' first imports (torch, SB3, the numba cache: a few seconds per process, paid once)
are timed apart and not counted, so the table compares steady-state throughput. Overhead per task: a no-op
task's round trip, and per trial (wall time of the 1-worker sweep minus the trials' own time
measured in the worker, per trial).

    python -m bench.bench_ray --quick        # ~3 min: 2 controllers x 4x4 cells x 1 s, 4 seeds x 32k steps
    python -m bench.bench_ray [--out results/bench]

Markdown to stdout; JSON to ``<out>/bench_ray.json``; figure ``<out>/bench_ray.png``.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from pneumatic_gym import cli

PPO_BENCH = {
    "n_envs": 8,
    "policy": "MlpPolicy",
    "normalize": {"norm_obs": True, "norm_reward": True},
    "env_kwargs": {"randomize": True},
    "n_steps": 256,
    "batch_size": 512,
    "n_epochs": 2,
    "policy_kwargs": {"net_arch": [32, 32], "activation_fn": "tanh"},
}
"""A small PPO config: the sweep measures the engine, not the learning."""


@dataclass
class Args:
    """Speed-up of the Ray engine with 1 and 2 workers, and its per-task overhead."""

    quick: bool = False
    """small map and short runs (~3 min)"""
    out: str = "results/bench"
    """folder of bench_ray.json and bench_ray.png"""


def _noop(x):
    return x


def _warm(_):
    """Load what a task needs once per process (torch, SB3, numba kernels, the cascade's gains):
    the timings then compare steady-state throughput; the start-up is reported apart."""
    import stable_baselines3  # noqa: F401

    from pneumatic_gym.benchmark import robustness_map as R
    from pneumatic_gym.rl import train  # noqa: F401
    from pneumatic_gym.rl.loading import load_agent

    R._agent({"spec": "cascade", "env_id": "ServoPneumatic-v0"}, load_agent)
    R.references("ServoPneumatic-v0", 1)
    return os.getpid()


def robustness_map(engine, quick: bool) -> tuple[float, int]:
    from pneumatic_gym.benchmark import robustness_map as R
    from pneumatic_gym.rl.loading import load_agent

    n, steps = (4, 1000) if quick else (6, 2000)
    nominal = R.nominal_params("ServoPneumatic-v0")
    axes = [R.parse_axis(f"load_mass_kg=0:3:{n}", nominal), R.parse_axis(f"coulomb_friction_n=x0.5:x3:{n}", nominal)]
    agents = [
        {"name": a, "spec": a, "env_id": "ServoPneumatic-v0", "gains_dir": None, "vecnormalize": None}
        for a in ("pid", "cascade")
    ]
    t0 = time.perf_counter()
    res = R.run_map(agents, "ServoPneumatic-v0", axes, engine, n_per_kind=1, n_steps=steps, loader=load_agent)
    assert not res["errors"], res["errors"]
    return time.perf_counter() - t0, res["n_cells"]


def seed_sweep(workers: int | None, quick: bool, root: Path, tag: str) -> tuple[float, float, int]:
    """(wall s, sum of the trials' own s, trials) of train.py --seeds 0..3 [--ray --workers w]."""
    from pneumatic_gym.rl import train

    cfg = root / "configs"
    cfg.mkdir(exist_ok=True)
    total = 32_768 if quick else 131_072
    (cfg / "ppo.yml").write_text(yaml.safe_dump({"ServoPneumatic-v0": {**PPO_BENCH, "total_timesteps": total}}))
    argv = [
        "--config-dir",
        str(cfg),
        "--runs-dir",
        str(root / "runs"),
        "--name",
        tag,
        "--seeds",
        "0,1,2,3",
        "--suite-steps",
        "0",
        "--eval-freq",
        "0",
        "--checkpoint-freq",
        "0",
        "--no-progress-bar",
    ]
    if workers:
        argv += ["--ray", "--workers", str(workers)]
    t0 = time.perf_counter()
    folder = train.main(argv)
    wall = time.perf_counter() - t0
    trials = [json.loads(p.read_text()) for p in sorted((folder / "trials").glob("*.json"))]
    assert all(t["status"] == "ok" for t in trials), trials
    return wall, sum(t["train_seconds"] for t in trials), len(trials)


def main(argv=None) -> dict:
    args = cli.parse(Args, argv, description=__doc__, prog="python -m bench.bench_ray")
    out = Path(args.out)
    import ray

    from pneumatic_gym.ray_backend import Engine, init_ray

    load0 = os.getloadavg()
    res: dict = {
        "quick": args.quick,
        "cpus": os.cpu_count(),
        "load_avg_start": load0,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "map": {},
        "sweep": {},
    }
    quiet = Engine(log=lambda s: None)
    t0 = time.perf_counter()
    _warm(0)
    res["warmup_in_process_s"] = time.perf_counter() - t0
    res["map"]["in_process"], res["map"]["cells"] = robustness_map(quiet, args.quick)
    with tempfile.TemporaryDirectory() as tmp:
        res["sweep"]["in_process"], res["sweep"]["trial_s_in_process"], _ = seed_sweep(
            None, args.quick, Path(tmp), "serial"
        )
        for w in (1, 2):
            if ray.is_initialized():
                ray.shutdown()
            t0 = time.perf_counter()
            init_ray(workers=w)
            res[f"ray_start_s_{w}"] = time.perf_counter() - t0
            eng = Engine(use_ray=True, workers=w, log=lambda s: None)
            t0 = time.perf_counter()
            pids = {o.value for o in eng.map(_warm, range(4 * w))}
            res[f"warmup_ray_{w}_s"], res[f"warm_workers_{w}"] = time.perf_counter() - t0, len(pids)
            res["map"][f"ray_{w}"], _ = robustness_map(eng, args.quick)
            wall, own, n = seed_sweep(w, args.quick, Path(tmp), f"ray{w}")
            res["sweep"][f"ray_{w}"], res["sweep"][f"trial_s_ray_{w}"], res["sweep"]["trials"] = wall, own, n
            if w == 1:
                t0 = time.perf_counter()
                ray.get([ray.remote(num_cpus=1)(_noop).remote(i) for i in range(50)])
                res["noop_task_ms"] = (time.perf_counter() - t0) / 50 * 1e3
                res["overhead_per_trial_s"] = (wall - own) / n
        ray.shutdown()
    for k in ("map", "sweep"):
        res[k]["speedup_2_vs_1"] = res[k]["ray_1"] / res[k]["ray_2"]
    res["load_avg_end"] = os.getloadavg()
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_ray.json").write_text(json.dumps(res, indent=1))
    figure(res, out / "bench_ray.png")
    print(markdown(res))
    return res


def markdown(res: dict) -> str:
    m, s = res["map"], res["sweep"]
    lines = [
        f"Measured {res['date']}, {res['cpus']} CPUs, load average {res['load_avg_start'][0]:.1f} at the start, "
        f"{res['load_avg_end'][0]:.1f} at the end{' (--quick)' if res['quick'] else ''}.",
        "",
        "| job | in-process | Ray, 1 worker | Ray, 2 workers | speed-up 2 vs 1 |",
        "|---|---:|---:|---:|---:|",
        f"| robustness map, {m['cells']} (controller, cell) evaluations | {m['in_process']:.1f} s | "
        f"{m['ray_1']:.1f} s | {m['ray_2']:.1f} s | **{m['speedup_2_vs_1']:.2f}×** |",
        f"| seed sweep, {s['trials']} PPO trials | {s['in_process']:.1f} s | {s['ray_1']:.1f} s | "
        f"{s['ray_2']:.1f} s | **{s['speedup_2_vs_1']:.2f}×** |",
        "",
        f"Overhead: a no-op Ray task {res['noop_task_ms']:.1f} ms round trip; per sweep trial "
        f"{res['overhead_per_trial_s']:.2f} s (1-worker wall time minus the trials' own time, per trial); "
        f"Ray start-up {res['ray_start_s_2']:.1f} s and worker warm-up {res['warmup_ray_2_s']:.1f} s (2 workers; "
        f"in-process {res['warmup_in_process_s']:.1f} s), not counted above.",
    ]
    return "\n".join(lines)


def figure(res: dict, path: Path) -> None:
    from pneumatic_gym.benchmark.plots import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.2))
    jobs = [("robustness map", res["map"]), ("seed sweep", res["sweep"])]
    labels = ["in-process", "Ray, 1 worker", "Ray, 2 workers"]
    for j, (_name, d) in enumerate(jobs):
        vals = [d["in_process"], d["ray_1"], d["ray_2"]]
        bars = ax.barh(
            [j + 0.27 * (k - 1) for k in range(3)],
            vals,
            height=0.25,
            color=["0.6", "tab:blue", "tab:orange"],
            label=labels if j == 0 else None,
        )
        ax.text(max(vals) * 1.02, j, f"{d['speedup_2_vs_1']:.2f}×", va="center", fontsize=9)
        del bars
    ax.set_yticks(range(len(jobs)), [n for n, _ in jobs])
    ax.set_xlabel("wall time [s]")
    ax.set_title(f"{res['cpus']} CPUs, load {res['load_avg_start'][0]:.1f}", fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_xlim(0, max(max(d["in_process"], d["ray_1"]) for _, d in jobs) * 1.18)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    main()
