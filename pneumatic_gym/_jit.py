"""The one place that holds the numba JIT options of every kernel.

``cache=True`` so a warm start skips compilation; ``error_model="numpy"`` drops the
Python-style division checks (about 25 % faster here; a division by zero yields inf/nan,
which the integrator's divergence guard reports). ``fastmath`` stays off so results are
bit-reproducible across processes. ``NUMBA_DISABLE_JIT=1`` turns every kernel into plain
Python for debugging and coverage.

Threading layer: ``prange`` under the default workqueue layer costs 150-200 us per call
on this machine, under ``omp`` 2-20 us. We ask for ``omp`` when it is available (the
user can still override with ``NUMBA_THREADING_LAYER``) and keep a serial batch kernel
for small batches and busy machines (see :mod:`pneumatic_gym.integrator`).
"""
from __future__ import annotations

import os

import numba

if "NUMBA_THREADING_LAYER" not in os.environ:
    # 'omp' first: much cheaper parallel-region launch than workqueue; numba falls back
    # in the listed order when a layer is missing.
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]

JIT_OPTIONS = dict(cache=True, nogil=True, error_model="numpy", fastmath=False)

njit = numba.njit(**JIT_OPTIONS)
"""Decorator for serial kernels."""

njit_parallel = numba.njit(parallel=True, **JIT_OPTIONS)
"""Decorator for kernels that use ``numba.prange``."""

JIT_DISABLED = bool(int(os.environ.get("NUMBA_DISABLE_JIT", "0") or 0))
