"""The one command-line dialect of every entry point (see :mod:`.dialect`); the commands
themselves are in :mod:`pneumatic_gym.commands` (the ``pneumatic-gym`` console script).

This package sits at the bottom of the import graph: any command module may use it.
"""

from __future__ import annotations

from .dialect import POSITIONAL, build_parser, build_subparsers, field_docs, parse, parse_subcommand

__all__ = ["POSITIONAL", "build_parser", "build_subparsers", "field_docs", "parse", "parse_subcommand"]
