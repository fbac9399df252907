"""A fingerprint of the simulator's sources, stored with tuned gains and trained models.

Gains and policies are only as valid as the plant they were fitted on; evaluate.py warns
when the physics or env code changed since (re-run ``python -m agents.tune_pid`` / train.py).
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import pneumatic_gym

_ROOT = Path(pneumatic_gym.__file__).resolve().parent


def physics_fingerprint() -> str:
    """sha256 (first 16 hex digits) over pneumatic_gym's .py and data/*.json files."""
    h = hashlib.sha256()
    for p in sorted(list(_ROOT.rglob("*.py")) + list(_ROOT.glob("data/*.json"))):
        if "__pycache__" in p.parts:
            continue
        h.update(str(p.relative_to(_ROOT)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]
