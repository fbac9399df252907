"""The documentation: generated tables current, every page in the nav, the README short and
holding exactly the two set-up commands CI runs."""

import re
from pathlib import Path

import yaml

from tools.doctables import DOCS, main

ROOT = Path(__file__).parents[1]
INSTALL = 'python3 -m venv .venv && . .venv/bin/activate && pip install -c constraints.txt -e ".[all]"'


def test_generated_blocks_are_current():
    assert main(["--check"]) == 0, "regenerate with: python -m tools.doctables"


def test_every_page_is_in_the_nav():
    nav = yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"]
    listed = set()
    for item in nav:
        for page in item.values():
            listed |= (
                set(p if isinstance(p, str) else next(iter(p.values())) for p in page)
                if isinstance(page, list)
                else {page}
            )
    assert listed == {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")}
    assert nav[-1] == {"Distributed (Ray)": "distributed.md"}


def test_readme_is_short_and_has_the_two_setup_commands():
    readme = (ROOT / "README.md").read_text()
    assert len(readme) < 12_000
    for cmd in ("python evaluate.py", "python -m pytest -q"):
        assert f"{INSTALL} && {cmd}\n" in readme
    assert (ROOT / ".ci" / "run").read_text().rstrip().endswith("python -m pytest -q")


def test_docs_python_blocks_run():
    for page in sorted(DOCS.rglob("*.md")):
        for i, code in enumerate(re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)):
            exec(compile(code.replace("range(2000)", "range(50)"), f"{page.name} block {i}", "exec"), {})
