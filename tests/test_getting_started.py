"""The Getting started page works as written: the install note comes before the install, and
each shell command runs in the short-budget form the page gives it (its Python blocks run in
tests/test_docs.py)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tools.docsnippets import shell_commands

ROOT = Path(__file__).parents[1]
PAGE = ROOT / "docs" / "index.md"
COMMANDS = shell_commands(PAGE.read_text())


def test_the_cpu_index_note_comes_before_the_install_command():
    text = PAGE.read_text()
    note = text.index("--extra-index-url https://download.pytorch.org/whl/cpu")
    assert note < text.index('pip install -c constraints.txt -e ".[all]"')
    assert "torch" in text[:note] and "2.13.0" in text[:note]


def test_the_page_runs_the_main_commands():
    documented = [c.documented for c in COMMANDS]
    assert "python evaluate.py" in documented and "python train.py" in documented
    assert all(c.under_test or c.why for c in COMMANDS)


@pytest.mark.parametrize("cmd", [c for c in COMMANDS if c.under_test], ids=lambda c: c.documented)
def test_shell_command_runs(cmd, tmp_path):
    line = cmd.under_test.replace("$TMP", str(tmp_path))
    assert line.startswith("python ")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(
        [sys.executable, *line.split()[1:]], cwd=ROOT, env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-3000:]
    if cmd.documented == "python evaluate.py":
        assert "## Benchmark: ServoPneumatic-v0" in done.stdout  # the heading the page quotes
        summary = json.loads((tmp_path / "benchmark" / "summary.json").read_text())
        assert list(summary["agents"]) == ["pid", "cascade"] and summary["n_scenarios"] == 18
    if cmd.documented == "python train.py":
        run = tmp_path / "runs" / "quick"
        assert (run / "model.zip").exists() and (run / "vecnormalize.pkl").exists()
