"""Benchmark figures: tracking traces and a comparison chart.

* ``trace_<agent>_<scenario>.png``: every controller alone on each of ``PER_AGENT`` (a step
  and a sine on the hard plant: the cases that separate controllers);
* ``trace_<scenario>.png``: the agents side by side on each of ``REPRESENTATIVE``;
* ``comparison.png``: every metric's geometric-mean ratio to the PID.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from pneumatic_gym.atomic import atomic_savefig

REPRESENTATIVE = ("multistep-0/nominal", "sine-0/hard", "chirp-0/rand-0", "scurve-0/light")
PER_AGENT = ("step-0/hard", "sine-0/hard")


def slug(s: str) -> str:
    """A file-name-safe form of an agent or scenario name ("run:last" -> "run-last")."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", s.replace("/", "_"))


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend (imported on first use: plotting is optional)."""
    import matplotlib

    matplotlib.use("Agg")  # files only; no display needed
    import matplotlib.pyplot as plt

    return plt


def trace_figure(name: str, traces: dict, scenario_index: int, task: str, dt_s: float, path: Path) -> None:
    """Reference and response, both chamber pressures and both valve currents, per agent."""
    plt = pyplot()
    agents = list(traces)
    fig, axes = plt.subplots(3, len(agents), figsize=(5.2 * len(agents), 7.5), sharex=True, squeeze=False)
    key, scale, unit = ("force_n", 1.0, "N") if task == "force" else ("x_m", 1e3, "mm")
    for c, a in enumerate(agents):
        tr = traces[a][scenario_index]
        t = np.arange(len(tr["ref"])) * dt_s
        ax = axes[0, c]
        ax.plot(t, tr["ref"] * scale, "k--", lw=1.2, label="reference")
        ax.plot(t, tr[key] * scale, lw=1.2, label=a)
        ax.set_ylabel(f"{'force' if task == 'force' else 'position'} [{unit}]")
        ax.set_title(f"{a}: {name}", fontsize=9)
        ax.legend(fontsize=8, loc="best")
        axes[1, c].plot(t, tr["p1_pa"] / 1e5, label="p1")
        axes[1, c].plot(t, tr["p2_pa"] / 1e5, label="p2")
        axes[1, c].set_ylabel("pressure [bar abs]")
        axes[1, c].legend(fontsize=8)
        axes[2, c].plot(t, tr["currents_a"][:, 0], lw=0.8, label="i1")
        axes[2, c].plot(t, tr["currents_a"][:, 1], lw=0.8, label="i2")
        axes[2, c].set_ylabel("current [A]")
        axes[2, c].set_xlabel("time [s]")
        axes[2, c].legend(fontsize=8)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)


def comparison_figure(aggregate: dict, path: Path) -> None:
    """Per-metric geometric-mean ratio to the PID (1 = PID; below 1 is better)."""
    plt = pyplot()
    names = [a for a in aggregate if "normalized_to_pid" in aggregate[a]]
    keys: tuple[str, ...] = (
        "rmse",
        "mae",
        "iae",
        "itae",
        "overshoot_pct",
        "settling_time_s",
        "steady_state_error",
        "control_effort",
        "action_smoothness",
        "air_consumption_kg",
    )
    ratio = {a: {k: aggregate[a]["normalized_to_pid"].get(k, math.nan) for k in keys} for a in names}
    # a metric no agent has a finite ratio for (e.g. overshoot on references without a step, or the
    # PID at zero) would be an empty slot: leave it out and say so under the axis
    left_out = [k for k in keys if not any(math.isfinite(ratio[a][k]) and ratio[a][k] > 0 for a in names)]
    keys = tuple(k for k in keys if k not in left_out)
    fig, ax = plt.subplots(figsize=(11, 4.2))
    w = 0.8 / max(1, len(names))
    for j, a in enumerate(names):
        vals = [ratio[a][k] for k in keys]
        ax.bar(np.arange(len(keys)) + j * w, vals, w, label=a)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xticks(np.arange(len(keys)) + w * (len(names) - 1) / 2)
    ax.set_xticklabels(keys, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("ratio to PID (geometric mean)")
    ax.set_yscale("log")
    ax.legend()
    if left_out:
        ax.set_title(f"not shown (no finite ratio to the PID): {', '.join(left_out)}", fontsize=8, loc="left")
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)


def write_figures(result: dict, scenarios, task: str, dt_s: float, out: Path) -> list[Path]:
    names = [s.name for s in scenarios]
    paths = []
    for rep in PER_AGENT:
        if rep in names:
            for a in result["traces"]:
                p = out / f"trace_{slug(a)}_{slug(rep)}.png"
                trace_figure(rep, {a: result["traces"][a]}, names.index(rep), task, dt_s, p)
                paths.append(p)
    for rep in REPRESENTATIVE:
        if rep in names:
            p = out / f"trace_{slug(rep)}.png"
            trace_figure(rep, result["traces"], names.index(rep), task, dt_s, p)
            paths.append(p)
    if len(result["aggregate"]) > 1:
        p = out / "comparison.png"
        comparison_figure(result["aggregate"], p)
        paths.append(p)
    return paths
