"""The one place that holds the numba JIT options of every kernel, and their cache.

``cache=True`` so a warm start skips compilation; ``error_model="numpy"`` drops the
Python-style division checks (about 25 % faster here; a division by zero yields inf/nan,
which the integrator's divergence guard reports). ``fastmath`` stays off so results are
bit-reproducible across processes. ``NUMBA_DISABLE_JIT=1`` turns every kernel into plain
Python for debugging and coverage.

Cache: numba keys a cached function on its own file only, so a kernel that calls a kernel
of another file would keep stale machine code after that file changes. Our kernels are
therefore cached under a folder named after a hash of the whole package's sources (any
edit starts a fresh cache), in ``$NUMBA_CACHE_DIR`` or the user cache folder, else the
temp folder; where none is writable, or ``PNEUMATIC_GYM_NUMBA_CACHE=0``, caching is
switched off (logged, not fatal).

Threading layer: ``prange`` under the default workqueue layer costs 150-200 us per call
on this machine, under ``omp`` 2-20 us. We ask for ``omp`` when it is available (the
user can still override with ``NUMBA_THREADING_LAYER``) and keep a serial batch kernel
for small batches and busy machines (see :mod:`pneumatic_gym.integrator`).
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
from pathlib import Path
from typing import Any

import numba

log = logging.getLogger("pneumatic_gym")
PACKAGE_DIR = Path(__file__).resolve().parent

if "NUMBA_THREADING_LAYER" not in os.environ:
    # 'omp' first: much cheaper parallel-region launch than workqueue; numba falls back
    # in the listed order when a layer is missing.
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]  # type: ignore[attr-defined]


def _fingerprint() -> str:
    h = hashlib.sha1(numba.__version__.encode())
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        h.update(str(path.relative_to(PACKAGE_DIR)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


FINGERPRINT = _fingerprint()


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def _prune(base: Path, keep: int = 4) -> None:
    """Drop the caches of older package versions (folders named by other fingerprints)."""
    try:
        old = sorted(
            (p for p in base.iterdir() if p.is_dir() and p.name != FINGERPRINT),
            key=lambda p: p.stat().st_mtime,
            reverse=True,
        )
        for p in old[keep:]:
            import shutil

            shutil.rmtree(p, ignore_errors=True)
    except OSError:
        pass


def _choose_cache_dir() -> Path | None:
    bases = []
    if os.environ.get("NUMBA_CACHE_DIR"):
        bases.append(Path(os.environ["NUMBA_CACHE_DIR"]) / "pneumatic_gym")
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    bases.append(Path(xdg) / "pneumatic_gym" / "numba")
    bases.append(Path(tempfile.gettempdir()) / f"pneumatic_gym-numba-{os.getuid() if hasattr(os, 'getuid') else 0}")
    for base in bases:
        if _writable(base / FINGERPRINT):
            _prune(base)
            return base / FINGERPRINT
    return None


# PNEUMATIC_GYM_NUMBA_CACHE=0 switches caching off (e.g. a read-only, shared install)
CACHE_DIR = None if os.environ.get("PNEUMATIC_GYM_NUMBA_CACHE", "1") == "0" else _choose_cache_dir()


def _install_locator(cache_dir: Path) -> bool:
    """Register a numba cache locator for this package's files (numba's locator API)."""
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - numba layout changed
        return False
    base = getattr(caching, "_CacheLocator", None)
    mixin = getattr(caching, "_SourceFileBackedLocatorMixin", None)
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    if base is None or mixin is None or impl is None:  # pragma: no cover
        return False

    class _PackageLocator(mixin, base):  # type: ignore[misc, valid-type]  # numba private API, found at run time
        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            rel = Path(py_file).resolve().relative_to(PACKAGE_DIR)
            self._cache_path = str(cache_dir / str(rel.parent).replace(os.sep, "_"))

        def get_cache_path(self):
            return self._cache_path

        def get_source_stamp(self):
            return FINGERPRINT  # the whole package: a dependency's edit invalidates too

        @classmethod
        def from_function(cls, py_func, py_file):
            try:
                Path(py_file).resolve().relative_to(PACKAGE_DIR)
            except (ValueError, OSError):
                return None
            return super().from_function(py_func, py_file)

    if not any(c.__name__ == "_PackageLocator" for c in impl._locator_classes):
        impl._locator_classes.insert(0, _PackageLocator)
    return True


CACHING = CACHE_DIR is not None and _install_locator(CACHE_DIR)
if not CACHING:
    log.info("pneumatic_gym: no writable numba cache folder; kernels compile at every start")

JIT_OPTIONS: dict[str, Any] = dict(cache=CACHING, nogil=True, error_model="numpy", fastmath=False)

njit = numba.njit(**JIT_OPTIONS)
"""Decorator for serial kernels."""

njit_inline = numba.njit(inline="always", **JIT_OPTIONS)
"""Decorator for small helpers of the integrator's step loop: inlined at numba-IR level,
so their array arguments cost no (atomic) reference-count updates per call."""

njit_parallel = numba.njit(parallel=True, **JIT_OPTIONS)
"""Decorator for kernels that use ``numba.prange``."""

JIT_DISABLED = bool(int(os.environ.get("NUMBA_DISABLE_JIT", "0") or 0))

if JIT_DISABLED:

    def to_fixed_tuple(array, length):
        """Plain-Python stand-in for numba's intrinsic (which only runs compiled)."""
        return tuple(array[:length])

else:
    from numba.np.unsafe.ndarray import to_fixed_tuple  # type: ignore[assignment]  # noqa: F401  (re-exported)
