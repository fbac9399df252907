"""Per-seed table of trained policies from an evaluate.py summary: each seed's suite scores,
and mean +- std per training config (agent names ``<config>_s<seed>``).

    python evaluate.py --agents runs/ppo_pos_s1,runs/ppo_pos_s2,runs/ppo_pos_s3 --out results/seeds
    python -m studies.seed_table results/seeds/summary.json
"""

from __future__ import annotations

import json
import re
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from pneumatic_gym import cli
from pneumatic_gym.envs import task_of

COLS = (
    ("rmse", "RMSE", 1e3),
    ("itae", "ITAE", 1e3),
    ("steady_state_error", "ss error", 1e3),
    ("action_smoothness", "mean abs du", 1.0),
    ("air_consumption_kg", "air [g]", 1e3),
)


@dataclass
class Args:
    """Per-seed table and mean +- std per training config of an evaluate.py summary."""

    summary: str = field(default="", metadata=cli.POSITIONAL)
    """summary.json written by evaluate.py"""


def table(summary: dict) -> str:
    force = task_of(summary["env_id"]) == "force"
    cols = [(k, h, 1.0 if force and k != "air_consumption_kg" and k != "action_smoothness" else s) for k, h, s in COLS]
    strongest = summary.get("strongest_baseline")
    u = "N" if force else "mm"
    units = {"RMSE": f" [{u}]", "ITAE": f" [{u} s^2]", "ss error": f" [{u}]"}
    head = [h + units.get(h, "") for _, h, _ in cols] + (
        [f"RMSE/{strongest}", f"ITAE/{strongest}"] if strongest else []
    )
    lines = ["| policy | seed | " + " | ".join(head) + " |", "|---" * (len(head) + 2) + "|"]
    groups = defaultdict(list)
    for name, agg in summary["agents"].items():
        m = re.fullmatch(r"(.+)_s(\d+)", name)
        if agg.get("kind") != "policy" or not m:
            continue
        groups[m.group(1)].append((int(m.group(2)), agg))
    for cfg, runs in sorted(groups.items()):
        vals = []
        for seed, agg in sorted(runs):
            row = [agg[k] * s for k, _, s in cols]
            if strongest:
                n = agg.get("normalized_to_strongest") or {}
                row += [n.get("rmse"), n.get("itae")]
            vals.append(row)
            lines.append(f"| {cfg} | {seed} | " + " | ".join("–" if v is None else f"{v:.3g}" for v in row) + " |")
        a = np.array([[np.nan if v is None else v for v in r] for r in vals], dtype=float)
        cells = []
        for col in a.T:
            col = col[np.isfinite(col)]
            if not len(col):
                cells.append("–")
            else:
                std = float(np.std(col, ddof=1)) if len(col) > 1 else 0.0
                cells.append(f"{float(np.mean(col)):.3g} ± {std:.2g}")
        lines.append(f"| **{cfg}** | mean ± std ({len(a)}) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    args = cli.parse(Args, argv, description=__doc__, prog="python -m studies.seed_table")
    with open(args.summary) as fh:
        print(table(json.load(fh)))


if __name__ == "__main__":
    main()
