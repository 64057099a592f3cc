"""Atomic file replacement: write beside the target, flush to disk, rename over it.

A process killed at any instant leaves either the old file or the new one, never a mix: the rename
(``os.replace``) is atomic on POSIX file systems. A leftover ``.<name>.<pid>.tmp`` of a kill is harmless.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def durable_replace(tmp: str | Path, target: str | Path) -> None:
    """Flush ``tmp`` to disk and rename it to ``target`` (atomic on POSIX)."""
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, target)


@contextmanager
def atomic_write(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on a clean exit it replaces ``path`` atomically, on an
    exception it is removed and ``path`` is left as it was."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        durable_replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


__all__ = ["atomic_write", "durable_replace"]
