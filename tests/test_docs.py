"""The documentation: generated tables current, every page in the nav, the README short and
holding exactly the two set-up commands CI runs, every page's Python blocks running."""

from pathlib import Path

import pytest
import yaml

from tools.docsnippets import run_python_blocks
from tools.doctables import DOCS, main

ROOT = Path(__file__).parents[1]
INSTALL = 'python3 -m venv .venv && . .venv/bin/activate && pip install -c constraints.txt -e ".[all]"'


def nav_pages(nav: list) -> list[str]:
    """The pages of a mkdocs nav, sections flattened."""
    pages = []
    for item in nav:
        value = item if isinstance(item, str) else next(iter(item.values()))
        pages += nav_pages(value) if isinstance(value, list) else [value]
    return pages


def test_generated_blocks_are_current():
    assert main(["--check"]) == 0, "regenerate with: python -m tools.doctables"


def test_every_page_is_in_the_nav():
    nav = yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"]
    listed = nav_pages(nav)
    assert sorted(listed) == sorted(p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md"))
    assert len(listed) == len(set(listed))
    assert nav[0] == {"Getting started": "index.md"}
    assert nav[-1] == {"Distributed (Ray)": "distributed.md"}


def test_readme_is_short_and_has_the_two_setup_commands():
    readme = (ROOT / "README.md").read_text()
    assert len(readme) < 6_000, "the README is one screen; details go to docs/"
    for cmd in ("python evaluate.py", "python -m pytest -q"):
        assert f"{INSTALL} && {cmd}\n" in readme
    assert (ROOT / ".ci" / "run").read_text().rstrip().endswith("python -m pytest -q")


@pytest.mark.parametrize("page", sorted(p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")))
def test_docs_python_blocks_run(page):
    """Each page's blocks top to bottom in one namespace, budgets cut (tools/docsnippets.py)."""
    run_python_blocks((DOCS / page).read_text(), page)
