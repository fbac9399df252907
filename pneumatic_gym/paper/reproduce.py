"""Reproduce the paper's simulations (a)-(l) with the calibrated ``paper`` preset.

    python -m pneumatic_gym.paper [--out results/paper]

Writes three figures like the paper's (displacement, velocity and both chamber pressures
for (a)-(d), (e)-(h) and (i)-(l)) and a table of every reported figure beside its
simulated value, tolerance band and pass/fail (``table.md``, ``table.json``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402

import pneumatic_gym as pg  # noqa: E402
from pneumatic_gym import cli  # noqa: E402
from pneumatic_gym.atomic import atomic_savefig, atomic_write_text  # noqa: E402
from pneumatic_gym.paper import figures as F  # noqa: E402

GROUPS = {"ad": "abcd", "eh": "efgh", "il": "ijkl"}
LABELS = {
    "a": "(a) +0.5/-0.5 A",
    "b": "(b) same, 5 kg",
    "c": "(c) -0.5/+0.5 A",
    "d": "(d) same, 5 kg",
    "e": "(e) +20 N",
    "f": "(f) -20 N",
    "g": "(g) +250 N hit",
    "h": "(h) -250 N hit",
    "i": "(i) +20 N, pressurized",
    "j": "(j) -20 N, pressurized",
    "k": "(k) +250 N hit, pressurized",
    "l": "(l) -250 N hit, pressurized",
}


@dataclass
class Args:
    """Reproduce the paper's simulations (a)-(l): figures and table."""

    out: str = "results/paper"
    """output folder of fig_*.png, table.md and table.json"""


# display units for the table: SI unit -> (scale, shown unit)
DISPLAY = {"s": (1e3, "ms"), "Pa": (1e-6, "MPa"), "m": (1e3, "mm"), "m/s": (1.0, "m/s"), "-": (1.0, "-")}


def plot_group(trajs: dict[str, pg.Trajectory], keys: str, title: str, path: Path) -> None:
    fig, ax = plt.subplots(3, 1, figsize=(7.0, 7.5), sharex=True)
    for k, color in zip(keys, ("C0", "C1", "C2", "C3")):
        tr = trajs[k]
        t_ms = tr.t * 1e3
        ax[0].plot(t_ms, tr.x * 1e3, color=color, label=LABELS[k])
        ax[1].plot(t_ms, tr.v, color=color)
        ax[2].plot(t_ms, tr.p1 * 1e-6, color=color, ls="-")
        ax[2].plot(t_ms, tr.p2 * 1e-6, color=color, ls="--")
    ax[0].set_ylabel("displacement x [mm]")
    ax[1].set_ylabel("velocity v [m/s]")
    ax[2].set_ylabel("pressure [MPa abs]\n(solid p1, dashed p2)")
    ax[2].set_xlabel("time [ms]")
    ax[0].legend(fontsize=8, loc="best")
    for a in ax:
        a.grid(alpha=0.3)
    ax[0].set_title(title)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=100)
    plt.close(fig)


def _show(value: float, unit: str) -> str:
    if not math.isfinite(value):
        return "—" if math.isnan(value) else ("∞" if value > 0 else "-∞")
    scale, _ = DISPLAY[unit]
    return f"{value * scale:.3g}"


def _band(r: dict) -> str:
    lo, hi, u = r["lo"], r["hi"], r["unit"]
    if math.isinf(hi):
        return f"≥ {_show(lo, u)}"
    if math.isinf(lo):
        return f"≤ {_show(hi, u)}"
    if lo == hi:
        return f"= {_show(lo, u)}"
    return f"{_show(lo, u)} … {_show(hi, u)}"


def table_markdown(rows: list[dict]) -> str:
    lines = ["| figure | unit | paper | accepted | simulated | pass |", "|---|---|---|---|---|---|"]
    for r in rows:
        what = r["what"].replace("|", "\\|")  # a literal | would split the Markdown cell
        lines.append(
            f"| {what} | {DISPLAY[r['unit']][1]} | {_show(r['target'], r['unit'])} | {_band(r)} | "
            f"{_show(r['simulated'], r['unit'])} | {'✔' if r['passed'] else '✘'} |"
        )
    n = sum(r["passed"] for r in rows)
    return "\n".join(lines) + f"\n\n{n} of {len(rows)} figures inside their bands.\n"


def main(argv=None) -> int:
    args = cli.parse(Args, argv, description=__doc__, prog="python -m pneumatic_gym.paper")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = pg.ActuatorParams.paper()
    trajs = F.run_paper(params)
    half = 0.5 * params.stroke_m
    rows = F.evaluate(trajs, half)
    extras = {k: v for k, v in F.values(trajs, half).items() if k not in F.BY_KEY}
    titles = {
        "ad": "High-speed runs (a)-(d)",
        "eh": "Elasticity, 1 atm: (e)-(h)",
        "il": "Elasticity, pressurized (p1 = p_sup, p2 = 815707 Pa): (i)-(l)",
    }
    for name, keys in GROUPS.items():
        plot_group(trajs, keys, titles[name], out / f"fig_{name}.png")
    md = table_markdown(rows)
    atomic_write_text(out / "table.md", md)
    clean = [{k: (v if not isinstance(v, float) or math.isfinite(v) else None) for k, v in r.items()} for r in rows]
    atomic_write_text(out / "table.json", json.dumps(dict(figures=clean, extras=extras), indent=1))
    print(md)
    print(f"figures and table written to {out}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
