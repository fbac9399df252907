"""The code of the documentation as the tests run it: Python blocks, and shell commands with the
short-budget forms the pages give them.

A page's ```` ```python ```` blocks run top to bottom in one namespace, as a reader runs them,
with the budgets of :data:`SHORTEN` cut. A ```` ```bash ```` block of a page that the tests run
is followed by a comment that gives, line for line, the form each command runs in under test::

    ```bash
    python evaluate.py
    ```
    <!-- test: python evaluate.py --agents pid,cascade --n-steps 50 --out $TMP/benchmark -->

A short form is the documented command with options added (so it cannot drift from it), or
``skip (why)``; ``$TMP`` is a scratch folder.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

SHORTEN = {
    "range(2000)": "range(50)",  # episode loops: 50 of the 2000 control steps
    "total_timesteps=200_000": "total_timesteps=1_024",  # SB3 training: one rollout
    "n_steps=2000)": "n_steps=20, n_per_kind=1, n_random_plants=0)",  # the suite: 18 scenarios of 20 steps
}
"""Text of a documented Python block -> what the tests run instead (budgets only)."""

PYTHON = re.compile(r"```python\n(.*?)```", flags=re.S)
BASH = re.compile(r"```bash\n(.*?)```\n(<!-- test:(.*?)-->)?", flags=re.S)


def python_blocks(text: str) -> list[str]:
    """The ```` ```python ```` blocks of a Markdown text, in order."""
    return PYTHON.findall(text)


def shorten(code: str) -> str:
    """``code`` with every budget of :data:`SHORTEN` cut."""
    for long, short in SHORTEN.items():
        code = code.replace(long, short)
    return code


def run_python_blocks(text: str, name: str) -> int:
    """Run the page's Python blocks, shortened, in one namespace; the number of blocks run."""
    namespace: dict = {"__name__": f"docs:{name}"}
    blocks = python_blocks(text)
    for i, code in enumerate(blocks):
        exec(compile(shorten(code), f"{name} block {i}", "exec"), namespace)
    return len(blocks)


@dataclass(frozen=True)
class Command:
    """A documented shell command and the form the tests run (None: skipped, with ``why``)."""

    documented: str
    under_test: str | None
    why: str = ""


def _lines(block: str) -> list[str]:
    """The commands of a shell block: one per line, comments and blank lines dropped."""
    out = []
    for line in block.splitlines():
        line = line.split(" #", 1)[0].strip() if not line.lstrip().startswith("#") else ""
        if line:
            out.append(line)
    return out


def shell_commands(text: str) -> list[Command]:
    """Every command of the page's ```` ```bash ```` blocks with its short form.

    ValueError when a block has no ``<!-- test: ... -->`` comment, when the comment does not
    give one line per command, or when a short form does not start with its command."""
    commands = []
    for block, comment, body in BASH.findall(text):
        documented = _lines(block)
        if not comment:
            raise ValueError(f"no <!-- test: ... --> comment after the shell block {documented}")
        forms = [line.strip() for line in body.strip().splitlines() if line.strip()]
        if len(forms) != len(documented):
            raise ValueError(f"{len(documented)} commands but {len(forms)} test forms: {documented}")
        for cmd, form in zip(documented, forms):
            if form.startswith("skip"):
                commands.append(Command(cmd, None, form[4:].strip(" ()")))
            elif form == cmd or form.startswith(cmd + " "):
                commands.append(Command(cmd, form))
            else:
                raise ValueError(f"the test form {form!r} does not start with the documented {cmd!r}")
    return commands
