"""How close the controllers are to what the actuator can do: a reach bound on suite v1.

    python -m studies.reach_bound [--scenarios results/benchmark/scenarios.csv] [--agents cascade,pid]

No controller moves the rod faster than full drive (both valves fully open, a1 = +-1,
a2 = -+1): from rest, the position reachable by time t lies between the full-drive runs in
the two directions. That gives, per scenario of the position suite, a lower bound on the
tracking error of *any* controller, with these idealizations, each in the controller's
favour:

* the rod may stop dead at the target (no braking distance, no overshoot);
* no friction uncertainty, sensor noise or latency; the plant is known exactly;
* after a reference jump (step, multistep), the rod was at rest on the old level with the
  chamber pressures of its choice (the best of a grid that holds the rod against gravity)
  and started at full drive ``PREVIEW_S`` before the jump: the env's longest preview, the
  earliest a causal controller can know of it; the error before the jump is not counted;
* every moving stretch (sine, chirp after their start, trapezoid, S-curve) counts as tracked
  exactly.

At t = 0 the rod starts at rest at ambient pressures (the env's start state), so the jump
of sine and chirp programs to their first value is bounded from the true start state.
Prints the bound's mean RMSE and ITAE per plant group and reference kind beside those of the
agents named (from the ``scenarios.csv`` of ``python evaluate.py``), and the bound's ratio to
the first of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pneumatic_gym import cli

PREVIEW_S = 0.05  # the env's longest preview offset (50 control steps of 1 ms)
N_PRESSURE_GRID = 6  # mean-pressure levels tried for the rest state before a jump


@dataclass
class Args:
    """Reach bound of the position suite (full drive from rest) beside the agents' scores."""

    scenarios: str = "results/benchmark/scenarios.csv"
    """per-scenario CSV of python evaluate.py"""
    agents: str = "cascade"
    """comma-separated agents of that CSV to compare; the bound's ratio is to the first"""

    def __post_init__(self):
        if not all(a.strip() for a in self.agents.split(",")):
            raise ValueError(f"--agents {self.agents!r}: a comma-separated list of agent names, none empty")


def _full_drive(params, x0_m: float, duration_s: float, direction: int, p1_pa=None, p2_pa=None, dt_s=1e-3):
    """Displacement [m] (>= 0, in ``direction``) at t = k dt_s under full drive from rest."""
    import pneumatic_gym as pg
    from pneumatic_gym.envs.task import MAX_CURRENT_A

    cur = (direction * MAX_CURRENT_A, -direction * MAX_CURRENT_A)
    tr = pg.simulate(params, duration_s, currents_a=cur, x0_m=x0_m, p1_0_pa=p1_pa, p2_0_pa=p2_pa, sample_dt_s=dt_s)
    return np.maximum(direction * (tr.x - x0_m), 0.0)


def _balanced_states(params) -> list[tuple[float, float]]:
    """Chamber pressures (p1, p2) [Pa] that hold the rod against gravity, from low to high mean."""
    pa, ps = params.ambient_pressure_pa, params.supply_pressure_pa
    g_load = params.moving_mass_kg * 9.81 * math.sin(params.inclination_rad)  # opposes +x
    out = []
    for p2 in np.linspace(pa, ps, N_PRESSURE_GRID):
        p1 = (p2 * params.area_annulus_m2 + pa * params.area_rod_m2 + g_load) / params.area_cap_m2
        if pa <= p1 <= ps:
            out.append((float(p1), float(p2)))
    return out or [(pa, pa)]


def _reach_after_jump(params, x_m: float, direction: int, duration_s: float, dt_s: float) -> np.ndarray:
    """Envelope over the balanced rest states of the full-drive displacement [m] from x_m."""
    return np.max(
        [_full_drive(params, x_m, duration_s, direction, p1, p2, dt_s) for p1, p2 in _balanced_states(params)], axis=0
    )


def scenario_bound(params, x0_m: float, ref: np.ndarray, dt_s: float) -> np.ndarray:
    """Lower bound [m] of |r_k - x_k| for k = 0..len(ref)-1 (x_k: position after step k)."""
    n = len(ref)
    dur = (n + 1) * dt_s
    up = _full_drive(params, x0_m, dur, +1, dt_s=dt_s)[1 : n + 1]
    down = _full_drive(params, x0_m, dur, -1, dt_s=dt_s)[1 : n + 1]
    e = np.maximum.reduce([ref - (x0_m + up), (x0_m - down) - ref, np.zeros(n)])
    d = np.abs(np.diff(ref))
    span = float(np.ptp(ref)) or 1.0
    jumps = [j + 1 for j in np.flatnonzero(d > 1e-3 * span) if j == 0 or abs(ref[j] - ref[j - 1]) < 0.01 * d[j]]
    lead = int(round(PREVIEW_S / dt_s))
    for i, k in enumerate(jumps):
        stop = jumps[i + 1] if i + 1 < len(jumps) else n
        r0, r1 = ref[k - 1], ref[k]
        direction = 1 if r1 > r0 else -1
        reach = _reach_after_jump(params, float(r0), direction, (stop - k + lead + 1) * dt_s, dt_s)
        # started `lead` steps before the jump: after step k + m it has had lead + m + 1 steps
        got = reach[lead + 1 : lead + 1 + (stop - k)]
        e[k:stop] = np.maximum(abs(r1 - r0) - got, 0.0)
    return e


def main(argv=None) -> int:
    import pneumatic_gym as pg
    from pneumatic_gym.benchmark.metrics import itae, rmse
    from pneumatic_gym.benchmark.suite import build_suite
    from pneumatic_gym.envs import MAX_EPISODE_STEPS

    args = cli.parse(Args, argv, description=__doc__, prog="python -m studies.reach_bound")
    dt = 1e-3
    rows = []
    for sc in build_suite("ServoPneumatic-v0"):
        opts = sc.episode.options
        params = pg.ActuatorParams(**opts["params"]) if "params" in opts else pg.ActuatorParams.paper()
        ref = np.asarray(opts["reference"]["values"][:MAX_EPISODE_STEPS], dtype=float)
        e = scenario_bound(params, float(opts["x0_m"]), ref, dt)
        rows.append({"name": sc.name, "kind": sc.kind, "plant": sc.plant, "rmse": rmse(e), "itae": itae(e, dt)})
    print(report(rows, _read_scenarios(args.scenarios, args.agents.split(","))))
    return 0


def _read_scenarios(path: str, agents: list[str]) -> dict[str, dict[str, dict[str, float]]]:
    import csv

    out: dict[str, dict[str, dict[str, float]]] = {a: {} for a in agents}
    with open(path) as fh:
        for row in csv.DictReader(fh):
            if row["agent"] in out:
                out[row["agent"]][row["scenario"]] = {"rmse": float(row["rmse"]), "itae": float(row["itae"])}
    missing = [a for a, v in out.items() if not v]
    if missing:
        raise SystemExit(f"--agents: {missing} not in {path}")
    return out


def report(rows: list[dict], agents: dict[str, dict[str, dict[str, float]]]) -> str:
    """Markdown: mean RMSE [mm] / ITAE [mm s^2] of the bound and each agent, by group and kind."""
    groups: dict[str, list[dict]] = {"all": rows}
    for r in rows:
        groups.setdefault("plant " + ("random" if r["plant"].startswith("rand") else r["plant"]), []).append(r)
    for r in rows:
        groups.setdefault("kind " + r["kind"], []).append(r)
    head = "| scenarios (RMSE mm / ITAE mm s²) | reach bound | " + " | ".join(f"`{a}`" for a in agents)
    head += f" | bound / `{next(iter(agents))}` |"
    lines = [head, "|---" * (3 + len(agents)) + "|"]
    for g, rs in groups.items():
        b = [1e3 * np.mean([r[m] for r in rs]) for m in ("rmse", "itae")]
        vals = [[1e3 * np.mean([per[r["name"]][m] for r in rs]) for m in ("rmse", "itae")] for per in agents.values()]
        cells = [f"{v[0]:.2f} / {v[1]:.2f}" for v in [b, *vals]]
        first = vals[0]
        ratio = f"{b[0] / first[0]:.2f} / {b[1] / first[1]:.2f}"
        lines.append(f"| {g} ({len(rs)}) | " + " | ".join(cells) + f" | {ratio} |")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
