"""The README's Python snippets run as printed (budgets cut as tools/docsnippets.py says)."""

from pathlib import Path

from tools.docsnippets import run_python_blocks

README = Path(__file__).parents[1] / "README.md"


def test_readme_python_blocks_run():
    assert run_python_blocks(README.read_text(), "README") == 3
