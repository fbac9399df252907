"""The one command-line dialect of every entry point (commands, studies, benches, tools).

A CleanRL-style ``Args`` dataclass whose field docstrings become ``--help`` (CleanRL uses tyro;
argparse plus the docstrings read from the class source keeps the dependency list short). The
rules, checked over every entry point by ``tests/test_cli.py``:

* one option per field, ``--field-name``; ``str``, ``int``, ``float``, ``bool``, ``Optional`` of
  those, and ``tuple[str, ...]`` (a repeatable option: ``--set a=1 --set b=2``);
* booleans are flags with their negation: ``--ray`` / ``--no-ray``, ``--figures`` / ``--no-figures``;
* a list is one comma-separated value: ``--agents pid,cascade``, ``--seeds 0,1,2``;
* each default is shown once: appended as ``(default: X)`` unless the field's docstring already
  says what the default is; a default that is a path on this machine is never printed;
* a tool that does several things takes a subcommand (:func:`parse_subcommand`);
* an operand (the logs of ``identify fit``) is a positional field: ``field(metadata=POSITIONAL)``,
  a ``tuple[str, ...]`` takes one or more values, any other type exactly one.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import os
import textwrap
import types
import typing
from typing import Any

POSITIONAL = {"positional": True}
"""Field metadata of an operand: ``logs: tuple[str, ...] = field(default=(), metadata=POSITIONAL)``."""
METAVARS = {int: "INT", float: "FLOAT", str: "STR"}
"""Placeholder of a valued option in --help, by field type."""


def field_docs(cls) -> dict[str, str]:
    """``{field: docstring}`` from the string literal written under each field."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    cls_def = tree.body[0]
    assert isinstance(cls_def, ast.ClassDef)
    body = cls_def.body
    docs = {}
    for a, b in zip(body, body[1:]):
        if (
            isinstance(a, ast.AnnAssign)
            and isinstance(a.target, ast.Name)
            and isinstance(b, ast.Expr)
            and isinstance(b.value, ast.Constant)
        ):
            docs[a.target.id] = " ".join(str(b.value.value).split())
    return docs


def _base_type(tp):
    """(the type inside ``Optional[...]``, whether it was optional)."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return args[0], True
    return tp, False


def _is_machine_path(value: Any) -> bool:
    return isinstance(value, str) and os.path.isabs(value)


def help_text(doc: str, default: Any) -> str:
    """The field's docstring with its default appended once (see the module docstring); ``%`` is
    escaped, since argparse formats help strings with it."""
    if not ("default" in doc.lower() or default in (None, (), "") or _is_machine_path(default)):
        shown = ("on" if default else "off") if isinstance(default, bool) else default
        doc = f"{doc} (default: {shown})"
    return doc.replace("%", "%%")


def _optional(conv):
    return lambda s: None if s.lower() == "none" else conv(s)


def add_fields(p: argparse.ArgumentParser, cls) -> None:
    """One option per field of the dataclass ``cls`` on the parser ``p``."""
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):
        flag = "--" + f.name.replace("_", "-")
        doc = docs.get(f.name, "")
        if f.metadata.get("positional"):
            many = typing.get_origin(hints[f.name]) is tuple
            p.add_argument(f.name, nargs="+" if many else None, metavar=f.name.upper(), help=help_text(doc, None))
            continue
        if typing.get_origin(hints[f.name]) is tuple:  # repeatable; None when not given
            p.add_argument(
                flag,
                dest=f.name,
                action="append",
                default=None,
                metavar="STR",
                help=help_text(doc + " (repeatable)", None),
            )
            continue
        tp, optional = _base_type(hints[f.name])
        factory: Any = f.default_factory
        default = f.default if factory is dataclasses.MISSING else factory()
        if tp is bool:
            p.add_argument(
                flag, dest=f.name, action=argparse.BooleanOptionalAction, default=default, help=help_text(doc, default)
            )
            continue
        conv = _optional(tp) if optional else tp
        p.add_argument(
            flag, dest=f.name, type=conv, default=default, metavar=METAVARS.get(tp, "STR"), help=help_text(doc, default)
        )


def build_parser(cls, description: str | None = None, prog: str | None = None) -> argparse.ArgumentParser:
    """The parser of the dataclass ``cls`` (what :func:`parse` uses; tests read it)."""
    p = argparse.ArgumentParser(
        prog=prog, description=description or inspect.cleandoc(cls.__doc__ or ""), formatter_class=_Formatter
    )
    add_fields(p, cls)
    return p


class _Formatter(argparse.RawDescriptionHelpFormatter):
    pass


def _instance(cls, ns: dict, p: argparse.ArgumentParser):
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if typing.get_origin(hints[f.name]) is tuple:
            ns[f.name] = tuple(ns[f.name] or ())
    try:
        return cls(**ns)
    except ValueError as exc:
        p.error(str(exc))


def parse(cls, argv=None, description: str | None = None, prog: str | None = None):
    """Parse ``argv`` into an instance of the dataclass ``cls`` (its __post_init__ validates;
    a ValueError there becomes argparse's usage error, exit 2)."""
    p = build_parser(cls, description, prog)
    return _instance(cls, vars(p.parse_args(argv)), p)


def build_subparsers(
    commands: dict[str, type], description: str | None = None, prog: str | None = None
) -> argparse.ArgumentParser:
    """A parser with one subcommand per ``{name: Args dataclass}``."""
    p = argparse.ArgumentParser(prog=prog, description=description, formatter_class=_Formatter)
    sub = p.add_subparsers(dest="_command", required=True, metavar="{" + ",".join(commands) + "}")
    p.subcommand_parsers = {}  # type: ignore[attr-defined]  # name -> its parser, for its own usage errors
    for name, cls in commands.items():
        doc = inspect.cleandoc(cls.__doc__ or "")
        sp = sub.add_parser(name, help=doc.split("\n")[0], description=doc, formatter_class=_Formatter)
        add_fields(sp, cls)
        p.subcommand_parsers[name] = sp  # type: ignore[attr-defined]
    return p


def parse_subcommand(commands: dict[str, type], argv=None, description: str | None = None, prog: str | None = None):
    """``(name, Args instance)`` of ``tool NAME --options`` over ``{name: Args dataclass}``."""
    p = build_subparsers(commands, description, prog)
    ns = vars(p.parse_args(argv))
    name = ns.pop("_command")
    return name, _instance(commands[name], ns, p.subcommand_parsers[name])  # type: ignore[attr-defined]
