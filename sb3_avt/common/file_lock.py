"""A lock across processes around the read-modify-write of one file (POSIX ``flock``).

Example:
    >>> with locked(Path("results/ours_simple_room.json")):  # doctest: +SKIP
    ...     rows = read(path); rows.update(new); write(path, rows)
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: one writer per file
    fcntl = None  # type: ignore[assignment]

__all__ = ["locked"]


@contextlib.contextmanager
def locked(path: str | os.PathLike) -> Iterator[None]:
    """Hold an exclusive lock for ``path`` (on ``.<name>.lock`` beside it): a second process that
    reads, updates and rewrites the same file waits, so neither loses the other's update.

    Raises:
        ValueError: the lock file cannot be opened (its folder is missing or read-only, or it is a symlink).
    """
    path = Path(path)
    lock = path.with_name(f".{path.name}.lock")
    flags = os.O_WRONLY | os.O_CREAT | os.O_APPEND | getattr(os, "O_NOFOLLOW", 0)  # never a symlink's target
    try:
        fd = os.open(lock, flags, 0o644)
    except OSError as e:
        raise ValueError(f"cannot lock {path}: {lock}: {e.strerror or e}") from None
    try:
        if fcntl is not None:
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing releases the lock
