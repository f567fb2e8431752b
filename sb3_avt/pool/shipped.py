"""The pools shipped inside the package, for users who installed the wheel without a clone.

The repository's ``zoo/meta`` (the meta policies of stage 1, the fine-tuned meta tracker and the
distilled student) is package data: the wheel carries it as ``sb3_avt/zoo/meta`` (in the source
tree ``sb3_avt/zoo`` is a link to ``zoo/``). The stages that only read a pool (the demo, the
evaluations, adversarial testing) open their ``--zoo`` with :func:`open_pool`, and so can a user's
script: a folder that exists is used as given; the default spelling ``zoo/<name>`` of a shipped pool
that does not exist where the user stands is read from the installed package; anything else is an
error naming the path and what is valid. Stages that write a pool (self-play, fine-tuning,
distillation) never resolve, so nothing is ever written into the installed package.

Example:
    >>> from sb3_avt.pool import open_pool
    >>> open_pool("zoo/meta").root  # doctest: +SKIP
    PosixPath('.../site-packages/sb3_avt/zoo/meta')
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path, PurePosixPath

from sb3_avt.pool.zoo import MANIFEST, Zoo, ZooError

__all__ = ["SHIPPED_POOLS", "open_pool", "resolve_pool", "shipped_pool"]

#: The pools the package carries, by name (``zoo/<name>`` in the repository).
SHIPPED_POOLS = ("meta",)


def shipped_pool(name: str) -> Path | None:
    """The installed copy of the shipped pool ``name``, or ``None`` where the package has none."""
    if name not in SHIPPED_POOLS:
        raise ValueError(f"no shipped pool {name!r}; valid: {list(SHIPPED_POOLS)}")
    root = Path(str(resources.files("sb3_avt"))) / "zoo" / name
    return root if (root / MANIFEST).is_file() else None


def resolve_pool(path: str | os.PathLike) -> Path:
    """``path`` if it exists, else the shipped copy for ``zoo/<name>`` of a shipped pool, else ``path``.

    A path that is neither stays as given, so the caller's "no such pool" error names what the user
    typed.
    """
    given = Path(path)
    if given.exists():
        return given
    parts = PurePosixPath(Path(path).as_posix()).parts
    if len(parts) == 2 and parts[0] == "zoo" and parts[1] in SHIPPED_POOLS:
        shipped = shipped_pool(parts[1])
        if shipped is not None:
            return shipped
    return given


def open_pool(path: str | os.PathLike = "zoo/meta", cache_size: int = 16) -> Zoo:
    """Open the pool at ``path``, falling back to the installed copy of a shipped pool.

    ``open_pool("zoo/meta")`` works from a clone (the repository's ``zoo/meta``) and from an empty
    folder after ``pip install`` of the wheel (the copy inside the package); a ``zoo/meta`` folder
    where you stand wins (:func:`resolve_pool`).

    Args:
        path: a pool folder (one holding ``manifest.json``) or ``zoo/<name>`` of a shipped pool.
        cache_size: policies kept loaded (see :class:`~sb3_avt.pool.zoo.Zoo`).

    Raises:
        ZooError: (a ``ValueError``) no pool at ``path`` and no shipped pool of that name.
    """
    resolved = resolve_pool(path)
    if not (resolved / MANIFEST).is_file():
        shipped = ", ".join(f"zoo/{name}" for name in SHIPPED_POOLS)
        raise ZooError(
            f"no pool at {path} (no {MANIFEST} there); valid: a pool folder holding {MANIFEST}, "
            f"or a shipped pool ({shipped})"
        )
    return Zoo.open(resolved, cache_size)
