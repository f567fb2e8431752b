"""The pools shipped inside the package, for users who installed the wheel without a clone.

The repository's ``zoo/meta`` (the meta policies of stage 1, the fine-tuned meta tracker and the
distilled student) is package data: the wheel carries it as ``sb3_avt/zoo/meta`` (in the source
tree ``sb3_avt/zoo`` is a link to ``zoo/``). The stages that only read a pool (the demo, the
evaluations, adversarial testing) resolve their ``--zoo`` with :func:`resolve_pool`: a folder that
exists is used as given; the default spelling ``zoo/<name>`` of a shipped pool that does not exist
where the user stands is read from the installed package. Stages that write a pool (self-play,
fine-tuning, distillation) never resolve, so nothing is ever written into the installed package.

Example:
    >>> resolve_pool("zoo/meta")  # doctest: +SKIP
    PosixPath('.../site-packages/sb3_avt/zoo/meta')
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path, PurePosixPath

from sb3_avt.pool.zoo import MANIFEST

__all__ = ["SHIPPED_POOLS", "resolve_pool", "shipped_pool"]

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
