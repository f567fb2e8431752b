"""What a writer killed between a file and its manifest write leaves in a pool, sorted for the next writer.

:class:`~sb3_avt.pool.zoo.Zoo` writes a file under a temporary name (``.tmp-*``), moves it to its
final name ``<role>/<role>-<step>-<sha256[:12]>.zip`` and only then lists it, all while it holds
the pool's lock. A kill in between leaves

- **temporary files**: under the lock, one older than the moment the lock was taken belongs to a
  writer that died (a live writer's are its own, written after it took the lock);
- **orphans**: an unlisted file in a role folder whose name is the pool's own form and whose content
  has the hash that name records: a checkpoint the pool wrote and never listed;
- **unknown files**: anything else unlisted (put there by hand, or by another program): reported, never
  deleted (:meth:`~sb3_avt.pool.zoo.Zoo.clean` deletes them when asked to).

A listed file is never among them. Symlinks are never followed: a link is an unknown file.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Iterable
from pathlib import Path

from sb3_avt.pool.files import MAX_FILE_BYTES, read_regular
from sb3_avt.pool.zoo_format import ZooError

__all__ = ["TMP_PREFIX", "Leftovers", "find_leftovers"]

TMP_PREFIX = ".tmp-"
_OWN_NAME = re.compile(r"^(?P<role>[a-z]+)-\d{10}-(?P<sha>[0-9a-f]{12})\.zip$")


@dataclasses.dataclass(frozen=True)
class Leftovers:
    """The unlisted files of a pool, by kind (see the module docstring)."""

    temporary: tuple[Path, ...] = ()
    orphans: tuple[Path, ...] = ()
    unknown: tuple[Path, ...] = ()

    def __bool__(self) -> bool:
        return bool(self.temporary or self.orphans or self.unknown)

    def describe(self, root: Path, removed: bool) -> str:
        """One line: what was (or would be) removed, and the unknown files left for the user."""
        parts = []
        gone = [*self.temporary, *self.orphans]
        if gone:
            verb = "removed" if removed else "found"
            parts.append(
                f"{verb} {len(self.temporary)} temporary files and {len(self.orphans)} unlisted checkpoints "
                f"of an interrupted write (e.g. {gone[0].relative_to(root)})"
            )
        if self.unknown:
            parts.append(
                f"{len(self.unknown)} files no entry lists, left alone (e.g. {self.unknown[0].relative_to(root)}; "
                "Zoo.clean() deletes them)"
            )
        return f"pool {root}: " + "; ".join(parts)


def find_leftovers(root: Path, folders: Iterable[Path], listed: set[Path], before_ns: int) -> Leftovers:
    """The unlisted files of the pool ``root``: its own ``.tmp-*`` files and those of its role
    ``folders`` (checked by the caller to lie inside it), sorted by kind.

    Args:
        root: the pool folder.
        folders: its role folders.
        listed: the paths (``root / entry.file``) the manifest lists.
        before_ns: a temporary file modified at or after this time (``st_mtime_ns``) is a live
            writer's, left alone.
    """
    temporary, orphans, unknown = [], [], []
    candidates = sorted(root.glob(f"{TMP_PREFIX}*"))
    for folder in folders:
        candidates += sorted(folder.iterdir())
    for path in (p for p in candidates if p not in listed):
        if path.is_symlink() or not path.is_file():
            if path.is_symlink():
                unknown.append(path)
            continue
        if path.name.startswith(TMP_PREFIX):
            if path.stat().st_mtime_ns < before_ns:
                temporary.append(path)
        elif _is_own_checkpoint(root, path):
            orphans.append(path)
        else:
            unknown.append(path)
    return Leftovers(tuple(temporary), tuple(orphans), tuple(unknown))


def _is_own_checkpoint(root: Path, path: Path) -> bool:
    """Whether ``path`` has the pool's own name form and the content that name's hash records."""
    match = _OWN_NAME.match(path.name)
    if match is None or match["role"] != path.parent.name:
        return False
    try:
        _, sha = read_regular(path, MAX_FILE_BYTES, root)
    except ZooError:
        return False
    return sha.startswith(match["sha"])
