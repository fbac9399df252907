"""Griffe extension for the API pages: Sphinx cross-reference roles become mkdocs-autorefs links.

The docstrings use Sphinx's roles (:func:`rhs`, :class:`~pneumatic_gym.ActuatorParams`,
:mod:`.pid`, ...), which mkdocstrings renders as raw text. Loaded in ``mkdocs.yml``
(``extensions: - tools/griffe_roles.py:SphinxRoles``), this rewrites each role, once the package is
loaded, into ``[`text`][full.path]`` when the name resolves (from the docstring's own scope, as
Sphinx resolves it: the object's members and imports, then its parents, then the package root)
to a public, documented object of a module that an API page renders; any other name (private,
external such as :func:`os.replace`, undocumented) becomes plain code. So the strict build fails
on no role, and every link it writes has a target. A paragraph ending in ``::`` (reST's literal
block marker) ends in ``:``.
"""

from __future__ import annotations

import glob
import re
from pathlib import Path
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|mod|meth|attr|data|exc|obj|const|type):`([^`]+)`")
"""A Sphinx role with its target (``title <target>`` and ``~`` as Sphinx reads them)."""

LITERAL = re.compile(r"(\S)::\n(\s*\n)")
"""A paragraph that ends in reST's ``::`` before an indented block."""

DIRECTIVE = re.compile(r"^::: (\S+)", flags=re.M)


def documented_modules(pattern: str) -> set[str]:
    """The identifiers of the ``::: identifier`` blocks of the pages matching the glob ``pattern``
    (relative to the working folder, where mkdocs runs, or absolute)."""
    found: set[str] = set()
    for page in sorted(glob.glob(pattern)):
        found.update(DIRECTIVE.findall(Path(page).read_text()))
    return found


def _lookup(collection: griffe.ModulesCollection, path: str) -> griffe.Object | griffe.Alias | None:
    try:
        obj = collection[path]
    except (KeyError, ValueError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None
    if obj.is_alias:
        try:
            return obj.final_target
        except (griffe.AliasResolutionError, griffe.CyclicAliasError):
            return None
    return obj


def candidates(name: str, obj: griffe.Object) -> list[str]:
    """Full paths that ``name`` may mean in the docstring of ``obj``, most specific first."""
    module = obj.module
    if name.startswith("."):  # relative to the current module (a package: its __init__) or its parent
        bases = [module.path] + ([module.parent.path] if module.parent is not None else [])
        return [f"{b}{name}" for b in bases]
    out = []
    first, _, rest = name.partition(".")
    try:
        target = obj.resolve(first)
        out.append(f"{target}.{rest}" if rest else target)
    except (griffe.NameResolutionError, griffe.AliasResolutionError):
        pass
    scope: griffe.Object | None = obj
    while scope is not None:
        out.append(f"{scope.path}.{name}")
        scope = scope.parent
    out.append(name)
    return out


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx roles into autorefs links (see the module docstring)."""

    def __init__(self, api_pages: str = "docs/api/*.md") -> None:
        super().__init__()
        self.documented = documented_modules(api_pages)

    def linkable(self, target: griffe.Object | griffe.Alias) -> bool:
        """A public object with a docstring (or documented members) inside a rendered module."""
        parts = target.path.split(".")
        if any(p.startswith("_") for p in parts) or not target.has_docstrings:
            return False
        return target.module.path in self.documented

    def resolve(self, name: str, obj: griffe.Object, loader: griffe.GriffeLoader) -> str | None:
        """The full path ``name`` links to, or None to leave it as code."""
        for path in candidates(name, obj):
            top = path.split(".")[0]
            if top not in loader.modules_collection:
                if top not in {"pneumatic_gym", "tools"}:
                    continue
                try:
                    loader.load(top)
                except (ImportError, OSError):
                    continue
            target = _lookup(loader.modules_collection, path)
            if target is not None:
                return target.path if self.linkable(target) else None
        return None

    def rewrite(self, text: str, obj: griffe.Object, loader: griffe.GriffeLoader) -> str:
        """``text`` with every role a link or plain code."""

        def sub(m: re.Match) -> str:
            body = re.sub(r"\s*\n\s*", "", m.group(1)).strip()  # a target wrapped over two lines
            titled = re.fullmatch(r"(.+?)\s*<(.+)>", body)
            title, name = (titled.group(1), titled.group(2)) if titled else (None, body)
            short = name.startswith("~")
            name = name.lstrip("~")
            shown = title or (name.rsplit(".", 1)[-1] if short else name.lstrip("."))
            path = self.resolve(name, obj, loader)
            return f"[`{shown}`][{path}]" if path else f"`{shown}`"

        return LITERAL.sub(r"\1:\n\2", ROLE.sub(sub, text))

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        """Rewrite every docstring of the package once it is loaded (so its names resolve)."""
        stack: list[griffe.Object] = [pkg]
        while stack:
            obj = stack.pop()
            if obj.docstring is not None:
                obj.docstring.value = self.rewrite(obj.docstring.value, obj, loader)
            stack.extend(m for m in obj.members.values() if not m.is_alias)  # type: ignore[misc]
