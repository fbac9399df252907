"""The behavioural fingerprint ignores source edits that compute the same numbers and
catches the ones that do not (each variant runs in its own process on a copy of the package)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import pneumatic_gym
from pneumatic_gym.fingerprint import behaviour_fingerprint

PKG = Path(pneumatic_gym.__file__).resolve().parent
FRICTION = "physics/friction.py"
STRIBECK_LINE = "    e = math.exp(-q * q)\n"  # in lugre_slope, which the model runs


def _variant(tmp_path: Path, name: str, edit) -> subprocess.Popen:
    root = tmp_path / name
    shutil.copytree(PKG, root / "pneumatic_gym", ignore=shutil.ignore_patterns("__pycache__"))
    path = root / "pneumatic_gym" / FRICTION
    src = path.read_text()
    assert STRIBECK_LINE in src
    path.write_text(edit(src))
    env = dict(os.environ, PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(root / "cache"))
    code = "import pneumatic_gym.fingerprint as f; print(f.__file__); print(f.behaviour_fingerprint())"
    return subprocess.Popen(
        [sys.executable, "-c", code], cwd=root, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _result(proc: subprocess.Popen, root: Path) -> str:
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err[-3000:]
    where, fp = out.strip().splitlines()[-2:]
    assert Path(where).resolve().is_relative_to(root.resolve())  # the copy ran, not the installed package
    return fp


@pytest.mark.slow
def test_comment_edit_keeps_and_physics_edit_changes_the_fingerprint(tmp_path):
    ref = behaviour_fingerprint()
    comment = _variant(
        tmp_path,
        "comment",
        lambda s: s.replace(
            STRIBECK_LINE, "    # a comment and a blank line change the sources, not the numbers\n\n" + STRIBECK_LINE
        ),
    )
    # exp(-q^2) -> exp(-q^2 * (1 + 1e-6)): a Stribeck curve one part in a million steeper
    physics = _variant(
        tmp_path,
        "physics",
        lambda s: s.replace(STRIBECK_LINE, STRIBECK_LINE.replace("-q * q", "-q * q * (1.0 + 1e-6)")),
    )
    assert _result(comment, tmp_path / "comment") == ref
    assert _result(physics, tmp_path / "physics") != ref


def test_fingerprint_is_16_hex_digits_and_stable_in_process():
    fp = behaviour_fingerprint()
    assert len(fp) == 16 and int(fp, 16) >= 0
    behaviour_fingerprint.cache_clear()
    assert behaviour_fingerprint() == fp


def test_shipped_gains_and_policies_were_fitted_on_this_simulator():
    """Every tuned gain set and shipped policy records the fingerprint of the simulator it was
    fitted on; a physics change must come with a re-tune and retraining (evaluate.py warns)."""
    import json

    import yaml

    from pneumatic_gym.provenance import FINGERPRINT_KEY

    repo = PKG.parent
    now = behaviour_fingerprint()
    recorded = {}
    for gains in sorted((repo / "pneumatic_gym/control/gains").glob("*.json")):
        for env_id, entry in json.loads(gains.read_text()).items():
            recorded[f"{gains.name}:{env_id}"] = entry[FINGERPRINT_KEY]
    for cfg in sorted((repo / "agents/policies").glob("*/config.yaml")):
        recorded[cfg.parent.name] = yaml.safe_load(cfg.read_text())[FINGERPRINT_KEY]
    assert len(recorded) >= 6 and recorded == dict.fromkeys(recorded, now)
