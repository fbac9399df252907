"""Atomic file writes: a file is either its old or its new content, never half written.

Every writer goes to a temporary sibling (same folder, so the same file system) that
:func:`os.replace` then moves onto the target; a crash in between leaves the old file.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on error it is removed.

    The temporary name is unique per call (two processes saving one target never share it)
    and keeps the suffix (``.tmp-<pid>-<hex>-model.zip``), so savers that append a missing
    suffix (SB3's ``save``) write exactly there.
    """
    target = Path(path)
    tmp = target.with_name(f".tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}-{target.name}")
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())  # on disk before the rename, so a crash cannot leave it empty


@contextmanager
def atomic_open(path: str | os.PathLike, newline: str | None = None) -> Iterator:
    """A text file opened for writing (``csv.writer`` etc.); it replaces ``path`` only once closed
    without error."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline=newline) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())


def atomic_savefig(fig, path: str | os.PathLike, **kwargs) -> None:
    """``fig.savefig(path, **kwargs)`` atomically (the temporary name keeps the suffix, so the
    format is the same)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **kwargs)
