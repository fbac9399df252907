"""Tables of the documentation that are generated from the code (docs tooling, not physics).

    python -m tools.doctables            # rewrite the generated blocks of docs/*.md
    python -m tools.doctables --check    # exit 1 where a block is out of date

A generated block sits between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->``; tests
(tests/test_docs.py) fail when one differs from what the code generates.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from pneumatic_gym import cli
from pneumatic_gym.atomic import atomic_write_text
from pneumatic_gym.params import PARAMETER_TABLE, load_preset

DOCS = Path(__file__).resolve().parents[1] / "docs"
"""The docs folder of a source checkout (absent from a wheel)."""


@dataclass
class Args:
    """Rewrite (or check) the generated tables of docs/*.md."""

    check: bool = False
    """report stale blocks, change nothing (exit 1 where one is stale)"""
    docs: str | None = None
    """docs folder (default: the checkout's docs/)"""


def parameter_table_markdown(preset: str = "paper") -> str:
    """Field, unit, valid range, meaning, the preset's value and its source, one row per field."""
    prov = load_preset(preset)
    rows = ["| field | unit | valid range | meaning | `paper` value | source |", "|---|---|---|---|---|---|"]
    for name, s in PARAMETER_TABLE.items():
        lo = "(" if s.lo_open else "["
        rng = f"{lo}{s.lo:g}, {s.hi:g}]"
        rows.append(
            f"| `{name}` | {s.unit} | {rng} | {s.meaning} | {prov[name]['value']:.6g} | {prov[name]['source']} |"
        )
    return "\n".join(rows)


def arguments_table_markdown() -> str:
    """The env's Arguments table (from :class:`pneumatic_gym.envs.task.TaskSpec`)."""
    from pneumatic_gym.envs.task import arguments_table

    return arguments_table()


BLOCKS = {
    "params": ("parameters.md", parameter_table_markdown),
    "env-arguments": ("environment.md", arguments_table_markdown),
}
"""Generated block name -> (docs page, generator)."""


def _pattern(name: str) -> re.Pattern:
    return re.compile(rf"<!-- {name}:start -->\n(.*?)\n?<!-- {name}:end -->", flags=re.S)


def block(text: str, name: str) -> str:
    """The content of block ``name`` in ``text``; ValueError unless there is exactly one."""
    found = _pattern(name).findall(text)
    if len(found) != 1:
        raise ValueError(f"expected exactly one <!-- {name}:start --> ... <!-- {name}:end --> block")
    return found[0]


def update_block(path: str | Path, name: str, content: str) -> bool:
    """Rewrite block ``name`` of the file at ``path``; True if it changed."""
    path = Path(path)
    text = path.read_text()
    block(text, name)  # exactly one
    new = _pattern(name).sub(lambda m: f"<!-- {name}:start -->\n{content}\n<!-- {name}:end -->", text)
    if new != text:
        atomic_write_text(path, new)
    return new != text


def main(argv: list[str] | None = None) -> int:
    args = cli.parse(Args, argv, description=__doc__, prog="python -m tools.doctables")
    docs = DOCS if args.docs is None else Path(args.docs)  # None: resolved here, so --help shows no machine path
    stale = []
    for name, (page, make) in BLOCKS.items():
        path = docs / page
        if args.check:
            if block(path.read_text(), name) != make():
                stale.append(f"{path}: block {name}")
        elif update_block(path, name, make()):
            print(f"updated {path} ({name})")
    for s in stale:
        print(f"stale: {s}")
    return 1 if stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
