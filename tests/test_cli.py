"""Every entry point speaks the one dialect of :mod:`pneumatic_gym.cli.dialect`.

The entry points are found, not listed: the ``pneumatic-gym`` script itself, its commands
(``pneumatic_gym.commands.COMMANDS``) and every module of studies/, bench/ and tools/ that runs as
``__main__``; so a new study or bench that parses its own way fails here. Each one's ``--help``
(and each subcommand's) runs in-process and must exit 0 with: each default shown at most once
per option, no path of this machine, no ``BOOL`` metavar, every flag paired with its negation
(``--x, --no-x``), lists as one value (no ``nargs`` option). Statically, no module but the
dialect imports argparse.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import inspect
import re
import subprocess
import sys
from pathlib import Path

import pytest

from pneumatic_gym import commands

REPO = Path(__file__).resolve().parents[1]
FOLDERS = ("studies", "bench", "tools")
"""Checkout folders whose modules may be entry points (``python -m FOLDER.NAME``)."""
DIALECT = REPO / "pneumatic_gym" / "cli" / "dialect.py"
MACHINE_PATHS = ("/work/", "/root/", "/tmp/", "/home/", "/Users/", str(REPO))
SECTIONS = ("options:", "optional arguments:", "positional arguments:")
"""argparse's headings of the argument lists (the text around them is prose)."""


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(), filename=str(path))


def _imports_argparse(path: Path) -> bool:
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "argparse" for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "argparse":
            return True
    return False


def _runs_as_main(path: Path) -> bool:
    """A ``__main__.py`` or a module with a top-level ``if __name__ == "__main__":``."""
    if path.name == "__main__.py":
        return True
    for node in _tree(path).body:
        t = node.test if isinstance(node, ast.If) else None
        if (
            isinstance(t, ast.Compare)
            and isinstance(t.left, ast.Name)
            and t.left.id == "__name__"
            and any(isinstance(c, ast.Constant) and c.value == "__main__" for c in t.comparators)
        ):
            return True
    return False


def _folder_entry_points() -> list[str]:
    out = []
    for folder in FOLDERS:
        for path in sorted((REPO / folder).rglob("*.py")):
            if _runs_as_main(path):
                out.append(".".join(path.relative_to(REPO).with_suffix("").parts))
    return out


def _source(module: str) -> Path:
    spec = importlib.util.find_spec(module)
    assert spec is not None and spec.origin, module
    return Path(spec.origin)


def _entry_points() -> list:
    params = [pytest.param("pneumatic_gym.commands", id="pneumatic-gym")]
    for name, (module, _) in commands.COMMANDS.items():
        params.append(pytest.param(module, id=f"pneumatic-gym {name}"))
    params.append(pytest.param("pneumatic_gym.identify.validation", id="pneumatic_gym.identify.validation"))
    params += [pytest.param(m, id=m) for m in _folder_entry_points()]
    return params


def _help(main, argv: list[str], capsys) -> tuple[object, str]:
    """(exit code, stdout) of ``main(argv)``: argparse's --help exits, the script's returns."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().out


def _entries(text: str) -> list[tuple[str, str]]:
    """``(invocation, whole entry)`` of every argument listed under argparse's headings."""
    entries: list[list[str]] = []
    inside = False
    for line in text.splitlines():
        if line in SECTIONS:
            inside = True
        elif not line.strip():
            inside = False
        elif inside and re.match(r"  \S", line):
            entries.append([line])
        elif inside and entries:
            entries[-1].append(line)
    # the invocation ends where argparse's two-space gap before the help starts
    return [(lines[0].strip().split("  ")[0], "\n".join(lines)) for lines in entries]


def _problems(text: str) -> list[str]:
    """What in one --help breaks the dialect."""
    out = [f"a path of this machine ({p!r})" for p in MACHINE_PATHS if p in text]
    if re.search(r"\bBOOL\b", text):
        out.append("a BOOL metavar: a bool field is a --x/--no-x flag")
    for invocation, entry in _entries(text):
        if entry.count("(default:") > 1:
            out.append(f"{invocation}: '(default:' twice")
        if not invocation.startswith("-"):
            continue  # an operand (positional) may take several values
        opts = invocation.split(", ")
        if any("..." in o for o in opts):
            out.append(f"{invocation}: several values (nargs): a list is one comma-separated value")
        flags = [o for o in opts if " " not in o]  # no metavar: takes no value
        if flags and flags != ["-h", "--help"] and not (len(flags) == 2 and flags[1] == "--no-" + flags[0][2:]):
            out.append(f"{invocation}: a flag without its negation: make it a bool field (--x, --no-x)")
    return out


def _subcommands(text: str) -> list[str]:
    """The subcommands a dialect parser lists under its positional arguments: ``  {fit,design}``."""
    return [name for group in re.findall(r"^  \{([\w,-]+)\}", text, flags=re.M) for name in group.split(",")]


@pytest.mark.parametrize("module", _entry_points())
def test_entry_point_speaks_the_dialect(module, capsys):
    path = _source(module)
    assert not _imports_argparse(path), f"{path.relative_to(REPO)} imports argparse: parse with pneumatic_gym.cli"
    main = importlib.import_module(module).main
    assert inspect.signature(main).parameters, f"{module}.main takes no argv: main(argv=None), so tests call it"
    todo, problems = [[]], []
    while todo:
        sub = todo.pop()
        code, text = _help(main, [*sub, "--help"], capsys)
        where = " ".join([module, *sub, "--help"])
        assert code == 0, f"{where}: exit code {code}"
        assert text.startswith("usage:"), f"{where}: no usage on stdout"
        problems += [f"{where}: {p}" for p in _problems(text)]
        todo += [[*sub, name] for name in _subcommands(text)]
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize(
    "area",
    [
        pytest.param("pneumatic_gym", id="pneumatic_gym"),
        *[pytest.param(f, id=f) for f in FOLDERS],
        pytest.param(".", id="root scripts"),
    ],
)
def test_only_the_dialect_imports_argparse(area):
    """Helpers of an entry point count too: argparse lives in pneumatic_gym/cli/dialect.py alone."""
    root = REPO / area
    paths = sorted(root.glob("*.py")) if area == "." else sorted(root.rglob("*.py"))
    offenders = [str(p.relative_to(REPO)) for p in paths if p != DIALECT and _imports_argparse(p)]
    assert not offenders, f"import argparse outside the dialect: {offenders}"


def test_entry_point_folders_are_packages():
    """``python -m studies.NAME`` (and bench., tools.) needs the folder to be a package."""
    assert [f for f in FOLDERS if not (REPO / f / "__init__.py").exists()] == []


def test_the_script_refuses_an_unknown_command(capsys):
    assert commands.main(["no-such-command"]) == 2
    assert "unknown command 'no-such-command'" in capsys.readouterr().err


def test_python_m_pneumatic_gym_commands_is_the_console_script():
    """One subprocess: ``python -m pneumatic_gym.commands --help`` lists every command."""
    res = subprocess.run(
        [sys.executable, "-m", "pneumatic_gym.commands", "--help"],
        capture_output=True,
        text=True,
        cwd=REPO,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    assert all(name in res.stdout for name in commands.COMMANDS)
