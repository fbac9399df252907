"""Run agents on the benchmark suite and write the report (Markdown, JSON, CSV, PNG).

Aggregates: the mean over scenarios of every metric (NaN-skipping: step metrics exist only
where the reference has steps) and the *geometric* mean over scenarios of each metric's
ratio to the PID's on the same scenario (scale-free, so a 10 mm chirp and a 1 mm step
weigh the same). ``summary.json``: ``{"agents": {name: {"rmse", "itae",
"air_consumption_kg", ..., "normalized_to_pid": {...}}}, "env_id", "suite_version", ...}``.
"""
from __future__ import annotations

import csv
import json
import math
import time
from pathlib import Path

import numpy as np

from . import metrics as M
from .rollout import rollout
from .suite import SUITE_VERSION, Scenario

UNITS = {"position": ("m", 1e3, "mm"), "force": ("N", 1.0, "N")}
TABLE_COLS = ("rmse", "mae", "iae", "itae", "overshoot_pct", "rise_time_s", "settling_time_s",
              "steady_state_error", "control_effort", "action_smoothness", "air_consumption_kg",
              "air_consumption_nl")


def score(traces, scenarios: list[Scenario], task: str, dt_s: float) -> list[dict]:
    key = "force_n" if task == "force" else "x_m"
    rows = []
    for sc, tr in zip(scenarios, traces):
        m = M.episode_metrics(tr[key], tr["ref"], tr["actions"], float(tr["air_kg"].sum()), dt_s)
        m.update(scenario=sc.name, kind=sc.kind, plant=sc.plant, fault=bool(tr["fault"]), steps=len(tr["ref"]))
        rows.append(m)
    return rows


def aggregate(rows: list[dict], pid_rows: list[dict] | None) -> dict:
    agg = {}
    for k in TABLE_COLS:
        vals = np.array([r[k] for r in rows], dtype=float)
        agg[k] = float(np.nanmean(vals)) if np.isfinite(vals).any() else math.nan
    agg["faults"] = int(sum(r["fault"] for r in rows))
    if pid_rows is not None:
        norm = {}
        for k in TABLE_COLS:
            ratios = np.array([M.normalized({k: r[k]}, {k: p[k]})[k] for r, p in zip(rows, pid_rows)])
            ok = np.isfinite(ratios) & (ratios > 0)
            norm[k] = float(np.exp(np.mean(np.log(ratios[ok])))) if ok.any() else math.nan
        agg["normalized_to_pid"] = norm
    return agg


def run_benchmark(agents: list[tuple[str, object]], env_id: str, scenarios: list[Scenario], n_steps: int,
                  dt_s: float, progress: bool = True) -> dict:
    """``{"traces": {name: [...]}, "rows": {name: [...]}}``; the first agent must be the PID."""
    task = "force" if "Force" in env_id else "position"
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n_steps * len(agents), desc="benchmark", unit="step", leave=False)
    traces, rows = {}, {}
    for name, agent in agents:
        if bar is not None:
            bar.set_postfix_str(name)
        traces[name] = rollout(agent, env_id, [s.episode for s in scenarios], n_steps, progress=bar)
        rows[name] = score(traces[name], scenarios, task, dt_s)
    if bar is not None:
        bar.close()
    return {"traces": traces, "rows": rows}


def _fmt(v: float, k: str, scale: float) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if k in ("rmse", "mae", "steady_state_error"):
        v = v * scale
    elif k in ("iae", "itae"):
        v = v * scale
    elif k == "air_consumption_kg":
        v = v * 1e3
    elif k in ("rise_time_s", "settling_time_s"):
        v = v * 1e3
    return f"{v:.3g}"


def headers(task: str) -> list[str]:
    _, _, u = UNITS[task]
    return [f"RMSE [{u}]", f"MAE [{u}]", f"IAE [{u} s]", f"ITAE [{u} s^2]", "overshoot [%]", "rise [ms]",
            "settling [ms]", f"ss error [{u}]", "effort [-]", "mean abs du [-]", "air [g]", "air [NL]"]


def markdown(result: dict, task: str, pid_name: str | None) -> str:
    _, scale, u = UNITS[task]
    lines = ["### Aggregate (mean over scenarios; ratio = geometric mean of per-scenario ratios to PID)", "",
             "| agent | " + " | ".join(headers(task)) + " | RMSE/PID | ITAE/PID | air/PID | faults |",
             "|---" * (len(TABLE_COLS) + 5) + "|"]
    for name, agg in result["aggregate"].items():
        n = agg.get("normalized_to_pid", {})
        lines.append(f"| {name} | " + " | ".join(_fmt(agg[k], k, scale) for k in TABLE_COLS) + " | " +
                     " | ".join(f"{n.get(k, math.nan):.3f}" for k in ("rmse", "itae", "air_consumption_kg")) +
                     f" | {agg['faults']} |")
    lines += ["", f"### Per scenario (RMSE [{u}], ITAE [{u} s^2], air [g]; ratio to PID)", ""]
    names = list(result["rows"])
    lines.append("| scenario | " + " | ".join(f"{a} RMSE | {a} ITAE | {a} air" for a in names) +
                 ("" if len(names) < 2 else " | " + " | ".join(f"{a}/PID RMSE" for a in names[1:])) + " |")
    lines.append("|---" * (1 + 3 * len(names) + max(0, len(names) - 1)) + "|")
    pid_rows = result["rows"].get(pid_name) if pid_name else None
    for j, sc in enumerate(result["rows"][names[0]]):
        cells = []
        for a in names:
            r = result["rows"][a][j]
            cells += [_fmt(r["rmse"], "rmse", scale), _fmt(r["itae"], "itae", scale),
                      _fmt(r["air_consumption_kg"], "air_consumption_kg", 1.0)]
        if pid_rows is not None:
            for a in names[1:]:
                cells.append(f"{result['rows'][a][j]['rmse'] / max(pid_rows[j]['rmse'], 1e-300):.2f}")
        lines.append(f"| {sc['scenario']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_outputs(result: dict, out: Path, env_id: str, task: str, scenarios: list[Scenario], pid_name: str | None,
                  notes: list[str]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    summary = {"env_id": env_id, "suite_version": SUITE_VERSION, "n_scenarios": len(scenarios),
               "created": time.strftime("%Y-%m-%dT%H:%M:%S"), "reference_agent": pid_name, "notes": notes,
               "units": {"rmse": UNITS[task][0], "itae": f"{UNITS[task][0]} s^2", "air_consumption_kg": "kg"},
               "agents": result["aggregate"]}
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=True) + "\n")
    (out / "scenarios.json").write_text(json.dumps(
        {"rows": result["rows"], "scenarios": [{"name": s.name, "kind": s.kind, "plant": s.plant,
                                                "seed": s.episode.seed, "env_kwargs": s.episode.env_kwargs,
                                                "params": s.episode.options.get("params"),
                                                "x0_m": s.episode.options.get("x0_m")} for s in scenarios]},
        indent=1) + "\n")
    with (out / "scenarios.csv").open("w", newline="") as fh:
        cols = ["agent", "scenario", "kind", "plant", "fault", "steps", *TABLE_COLS] + [f"{k}_over_pid" for k in TABLE_COLS]
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        pid_rows = result["rows"].get(pid_name) if pid_name else None
        for a, rows in result["rows"].items():
            for j, r in enumerate(rows):
                row = {"agent": a, **{k: r[k] for k in cols if k in r}}
                if pid_rows is not None:
                    n = M.normalized({k: r[k] for k in TABLE_COLS}, pid_rows[j])
                    row.update({f"{k}_over_pid": n[k] for k in TABLE_COLS})
                w.writerow(row)
    (out / "report.md").write_text(markdown(result, task, pid_name) + "\n")
