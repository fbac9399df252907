"""The package works without a writable numba cache, and reports where kernels live."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pneumatic_gym as pg
from pneumatic_gym import jit

ROOT = Path(__file__).parents[1]


def test_jit_status_reports_cache():
    st = pg.warmup()
    assert st["warmup_s"] is not None and st["warmup_s"] >= 0.0
    assert st["caching"] is jit.CACHING
    if jit.CACHING:  # the compiled kernels landed in the reported folder
        assert any(Path(st["cache_dir"]).rglob("*.nbi")), st["cache_dir"]


def test_no_writable_folder_means_no_cache(monkeypatch):
    monkeypatch.setattr(jit, "_writable", lambda path: False)
    assert jit._choose_cache_dir() is None


def test_cache_in_a_folder_named_by_the_sources(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert jit._choose_cache_dir() == tmp_path / "pneumatic_gym" / jit.FINGERPRINT


def test_runs_with_caching_off():
    env = dict(os.environ, PNEUMATIC_GYM_NUMBA_CACHE="0")
    code = (
        "import json, pneumatic_gym as pg; tr = pg.simulate(pg.ActuatorParams(), 0.005, (0.2, -0.2));"
        "assert tr.fault == 0.0; print(json.dumps(pg.jit_status()))"
    )
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert json.loads(res.stdout.strip().splitlines()[-1])["caching"] is False
