"""Check a built documentation site: links and anchors resolve, lists render as lists, no raw
Sphinx roles show.

    mkdocs build --strict --site-dir SITE && python -m tools.check_site SITE

mkdocs' own validation (``validation:`` in mkdocs.yml, failing under ``--strict``) checks the
links it writes from Markdown; this pass reads the HTML as a browser gets it, so it also covers
the links mkdocstrings and autorefs write into the API pages, the README's links into the site,
and Markdown that did not become what its author meant:

* every relative ``href`` and ``src`` names a file of the site, and every ``#fragment`` an
  ``id`` on that page;
* no paragraph or list item shows a line that starts with a list marker (``- ``, ``* ``,
  ``+ ``, ``1. ``): Python-Markdown renders a list that lacks a blank line before it, or a
  nested list indented by fewer than 4 spaces, as such text;
* no page shows a Sphinx role (``:func:`` and the like) as text.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

ROOT = Path(__file__).resolve().parents[1]
MARKER = re.compile(r"^\s*(?:[-*+]|\d+\.)\s")
ROLE = re.compile(r":(?:py:)?(?:func|class|mod|meth|attr|data|exc|obj|const):")
BLOCK_TEXT = {"p", "li"}
SKIP_TEXT = {"code", "pre", "script", "style"}  # not prose: a role there is quoted
VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}


class Page(HTMLParser):
    """One HTML page: its ids, its links, the own text of its paragraphs and list items."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.links: list[str] = []
        self.blocks: list[str] = []  # text of <p>/<li>, without nested blocks' text
        self.text: list[str] = []  # all visible text outside code
        self._stack: list[tuple[str, list[str] | None]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(a["id"] or "")
        if tag == "a" and a.get("name"):
            self.ids.add(a["name"] or "")
        for key in ("href", "src"):
            if a.get(key) and tag in ("a", "img", "link", "script", "source"):
                self.links.append(a[key] or "")
        if tag in VOID:
            return
        self._stack.append((tag, [] if tag in BLOCK_TEXT else None))

    def handle_endtag(self, tag: str) -> None:
        if tag in VOID:
            return
        while self._stack:
            name, buf = self._stack.pop()
            if buf is not None:
                self.blocks.append("".join(buf))
            if name == tag:
                break

    def handle_data(self, data: str) -> None:
        names = [name for name, _ in self._stack]
        if "nav" in names:  # navigation and tables of contents: heading texts, not prose
            return
        if not any(name in SKIP_TEXT for name in names):
            self.text.append(data)
        for name, buf in reversed(self._stack):
            if buf is not None:
                buf.append(data if name != "pre" else "")
                break


def parse(path: Path) -> Page:
    page = Page()
    page.feed(path.read_text(encoding="utf-8"))
    page.close()
    return page


def target_file(site: Path, page: Path, url: str) -> tuple[Path | None, str]:
    """(file the relative URL points to, its fragment); None for external or absolute URLs."""
    parts = urlsplit(url)
    if parts.scheme or parts.netloc or url.startswith(("/", "mailto:", "javascript:")):
        return None, ""
    if not parts.path:
        return page, unquote(parts.fragment)
    target = (page.parent / unquote(parts.path)).resolve()
    if target.is_dir() or parts.path.endswith("/"):
        target = target / "index.html"
    return target, unquote(parts.fragment)


def check_site(site: Path) -> list[str]:
    """Every problem found in the built site, as 'page: what'."""
    site = site.resolve()
    pages = {p.resolve(): parse(p) for p in sorted(site.rglob("*.html"))}
    problems = []
    for path, page in pages.items():
        name = path.relative_to(site).as_posix()
        if name == "404.html":
            continue
        for url in page.links:
            target, fragment = target_file(site, path, url)
            if target is None:
                continue
            if not target.exists():
                problems.append(f"{name}: link to a missing file: {url}")
            elif fragment and target.suffix == ".html" and fragment not in pages[target].ids:
                problems.append(f"{name}: link to a missing anchor: {url}")
        for block in page.blocks:
            for line in block.split("\n"):
                if MARKER.match(line):
                    problems.append(f"{name}: a list marker shows as text: {line.strip()[:70]!r}")
        text = "".join(page.text)
        for m in ROLE.finditer(text):
            problems.append(f"{name}: a raw Sphinx role: {text[m.start() : m.start() + 60]!r}")
    return problems


README_LINK = re.compile(r"\]\((docs/[^)#\s]+\.md)(?:#([^)\s]+))?\)")


def check_readme(site: Path, readme: Path = ROOT / "README.md") -> list[str]:
    """The README's links into docs/ name built pages and anchors that exist on them."""
    problems = []
    for md, fragment in README_LINK.findall(readme.read_text(encoding="utf-8")):
        rel = Path(md).relative_to("docs").with_suffix("")
        html = site / ("index.html" if rel.name == "index" else rel / "index.html")
        if rel.name == "index" and rel.parent != Path("."):
            html = site / rel.parent / "index.html"
        if not html.exists():
            problems.append(f"README.md: link to a missing page: {md}")
        elif fragment and fragment not in parse(html).ids:
            problems.append(f"README.md: link to a missing anchor: {md}#{fragment}")
    return problems


@dataclass
class Args:
    """Check a built site: links and anchors, list rendering, raw Sphinx roles."""

    site: str = field(default="", metadata={"positional": True})
    """the folder mkdocs built (--site-dir)"""


def main(argv: list[str] | None = None) -> int:
    from pneumatic_gym import cli

    args = cli.parse(Args, argv, description=__doc__, prog="python -m tools.check_site")
    problems = check_site(Path(args.site)) + check_readme(Path(args.site))
    for p in problems:
        print(p)
    print(f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
