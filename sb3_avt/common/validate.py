"""Validators shared by the typed configs: one line naming the bad value and what is valid."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

__all__ = [
    "is_positive_int",
    "require_apart",
    "require_folder",
    "require_positive_ints",
    "require_writable",
    "require_writable_file",
]


def is_positive_int(value: Any) -> bool:
    """Whether ``value`` is an int >= 1 (``True`` is not: YAML's ``yes`` must not pass as 1)."""
    return not isinstance(value, bool) and isinstance(value, int) and value >= 1


def require_positive_ints(obj: Any, *names: str, where: str = "") -> None:
    """``ValueError`` for the first attribute of ``names`` on ``obj`` that is not a positive int,
    named ``<where>.<name>`` (or ``<name>``)."""
    for name in names:
        value = getattr(obj, name)
        if not is_positive_int(value):
            label = f"{where}.{name}" if where else name
            raise ValueError(f"{label}={value!r} invalid; valid: a positive int")


def require_folder(path: str | os.PathLike, name: str) -> None:
    """``ValueError`` when ``path`` (the option ``name``) exists and is not a folder."""
    if Path(path).exists() and not Path(path).is_dir():
        raise ValueError(f"{name}={str(path)!r} is a file; valid: a folder (new or existing)")


def require_writable(path: str | os.PathLike, name: str) -> None:
    """``ValueError`` unless the folder ``path`` (the option ``name``) exists and is writable, or can
    be made: its nearest existing parent is a writable folder."""
    require_folder(path, name)
    _require_makeable(Path(path), name, str(path), "a writable folder")


def require_writable_file(path: str | os.PathLike, name: str) -> None:
    """``ValueError`` unless ``path`` (the option ``name``) is a file that can be (re)written: a
    writable regular file, or none yet in a folder that exists and is writable, or can be made."""
    path = Path(path)
    if path.exists() and not path.is_file():
        raise ValueError(
            f"{name}={str(path)!r} is not a regular file (a folder?); valid: a file (new or existing)"
        )
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"{name}={str(path)!r} cannot be written: it is read-only; valid: a writable file")
    _require_makeable(path.absolute().parent, name, str(path), "a file in a writable folder")


def _require_makeable(folder: Path, name: str, shown: str, valid: str) -> None:
    """``ValueError`` unless ``folder`` is a writable folder, or can be made: its nearest existing
    parent is one."""
    here = folder.absolute()
    while not here.exists():
        here = here.parent
    if not here.is_dir() or not os.access(here, os.W_OK | os.X_OK):
        what = "not a folder" if not here.is_dir() else "not writable"
        raise ValueError(f"{name}={shown!r} cannot be written: {here} is {what}; valid: {valid}")


def require_apart(pool: str | os.PathLike, run_dir: str | os.PathLike, names: tuple[str, str]) -> None:
    """``ValueError`` when the pool folder ``pool`` and the run folder ``run_dir`` (the options
    ``names``) are one folder or one holds the other (symlinks followed): a run deletes old
    checkpoints in its run folder, and would delete the pool's files with them."""
    for name, value in zip(names, (pool, run_dir), strict=True):
        require_folder(value, name)
    a, b = Path(pool).resolve(), Path(run_dir).resolve()
    if a == b or a in b.parents or b in a.parents:
        raise ValueError(
            f"{names[0]}={str(pool)!r} and {names[1]}={str(run_dir)!r} overlap (one is inside the other); "
            "valid: two separate folders"
        )
