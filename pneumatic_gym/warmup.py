"""Compile (or load from cache) every kernel up front, and say how long it took."""

from __future__ import annotations

import logging
import time

import numpy as np

from . import jit
from . import layout as L
from .integrator import advance, advance_batch
from .params import ActuatorParams
from .state import empty_history, initial_state

log = logging.getLogger("pneumatic_gym")
_STATUS: dict = {}


def warmup() -> dict:
    """Run each kernel once on a tiny problem; returns :func:`jit_status`.

    The first run on a machine compiles (about 15 s here) and fills the cache; later runs
    load it (well under a second). The time is logged at INFO on ``pneumatic_gym``.
    """
    if _STATUS.get("seconds") is not None:
        return jit_status()
    t0 = time.perf_counter()
    p = ActuatorParams()
    prm = p.pack()
    s = initial_state(p)
    h = empty_history(p, 5e-5)
    d = np.zeros(L.ND)
    advance(s, h, prm, 0.0, 0.0, 0.0, 5e-5, 1, d)
    for parallel in (False, True):
        advance_batch(
            s[None].copy(),
            h[None].copy(),
            prm[None],
            np.zeros((1, 2)),
            np.zeros(1),
            5e-5,
            1,
            np.zeros((1, L.ND)),
            parallel=parallel,
        )
    _STATUS["seconds"] = time.perf_counter() - t0
    log.info(
        "pneumatic_gym: numba kernels ready in %.1f s (cache %s)",
        _STATUS["seconds"],
        jit.CACHE_DIR if jit.CACHING else "off",
    )
    return jit_status()


def jit_status() -> dict:
    """{"caching", "cache_dir", "jit_disabled", "warmup_s"}: where compiled kernels live."""
    return {
        "caching": jit.CACHING,
        "cache_dir": str(jit.CACHE_DIR) if jit.CACHE_DIR else None,
        "jit_disabled": jit.JIT_DISABLED,
        "warmup_s": _STATUS.get("seconds"),
    }
