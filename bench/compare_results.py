"""Compare two result files (JSON) number by number: the check that a refactor changed nothing.

    python -m bench.compare_results BEFORE.json AFTER.json [--ignore created,notes]

Every number must be bit-identical (NaN equals NaN); strings under the ignored keys (time
stamps, prose) may differ. Exit status 0 when identical, 1 otherwise (the first differences
are printed). Used on ``summary.json`` of ``evaluate.py`` and ``table.json`` of
``python -m pneumatic_gym.paper``; see docs/reliability.md.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pneumatic_gym import cli

DEFAULT_IGNORE = ("created", "what", "notes", "description", "note")


@dataclass
class Args:
    """Compare two JSON result files number by number (exit 0 when identical, 1 otherwise)."""

    before: str = field(default="", metadata=cli.POSITIONAL)
    """the reference JSON file"""
    after: str = field(default="", metadata=cli.POSITIONAL)
    """the JSON file to compare with it"""
    ignore: str = ",".join(DEFAULT_IGNORE)
    """comma-separated keys to skip"""


def differences(a: Any, b: Any, ignore: set[str], path: str = "") -> list[str]:
    """Paths (and values) where the JSON trees a and b differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return [f"{path}: keys {sorted(set(a) ^ set(b))}"]
        return [d for k in a if k not in ignore for d in differences(a[k], b[k], ignore, f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: lengths {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, ignore, f"{path}[{i}]")]
    both_nan = isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)
    return [] if a == b or both_nan else [f"{path}: {a!r} != {b!r}"]


def main(argv: list[str] | None = None) -> int:
    args = cli.parse(Args, argv, description=__doc__, prog="python -m bench.compare_results")
    diffs = differences(
        json.loads(Path(args.before).read_text()),
        json.loads(Path(args.after).read_text()),
        set(filter(None, args.ignore.split(","))),
    )
    for d in diffs[:20]:
        print(d)
    print("identical" if not diffs else f"{len(diffs)} difference(s)")
    return 0 if not diffs else 1


if __name__ == "__main__":
    raise SystemExit(main())
