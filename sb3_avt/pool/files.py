"""Reading files a stranger may have made: regular files inside their folder, read with bounds.

Every pool file and every SB3 archive given on the command line is read through here:

- :func:`read_regular` reads a regular file (never a FIFO, a device or a folder) whose resolved
  path stays inside a given folder, refuses one larger than a bound before reading a byte of it,
  and hashes what it reads as it reads it (at most the bound plus one chunk is ever read);
- :func:`open_archive` opens a zip and refuses it, before any member is read, when a member
  declares more unpacked bytes than :data:`MAX_MEMBER_BYTES` or than :data:`MAX_PACK_RATIO` times
  its packed size (an archive bomb); Python's ``zipfile`` never unpacks more than a member
  declares, so this bounds every later read;
- :func:`load_tensors` reads one ``*.pth`` member as plain tensors (``weights_only``).

Example:
    >>> data, sha = read_regular("zoo/meta/tracker/x.zip", 2**30, root="zoo/meta")  # doctest: +SKIP
"""

from __future__ import annotations

import hashlib
import io
import os
import pickle
import re
import stat
import zipfile
import zlib
from pathlib import Path
from typing import Any

import torch as th

from sb3_avt.pool.zoo_format import ZooError

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_MEMBERS",
    "MAX_MEMBER_BYTES",
    "MAX_PACK_RATIO",
    "PACK_SLACK_BYTES",
    "load_tensors",
    "open_archive",
    "read_member",
    "read_regular",
    "stored_size",
]

#: Most bytes of a checkpoint file whose manifest entry records no size (SB3 writes a few MB).
MAX_FILE_BYTES = 2**30
#: Most unpacked bytes of one archive member.
MAX_MEMBER_BYTES = 2**30
#: Most members of one archive (SB3 writes six).
MAX_MEMBERS = 64
#: A member may unpack to at most this many times its packed size, plus :data:`PACK_SLACK_BYTES`
#: (SB3 stores its members unpacked; float tensors deflate by a few percent).
MAX_PACK_RATIO = 4
PACK_SLACK_BYTES = 2**20
_CHUNK = 2**20
_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def read_regular(
    path: str | os.PathLike,
    limit: int,
    root: str | os.PathLike | None = None,
    valid: str = "a regular file",
) -> tuple[bytes, str]:
    """The bytes of the regular file ``path`` and their sha256, read with a bound.

    Args:
        path: the file; symlinks are followed, but with ``root`` the file they lead to must be inside it.
        limit: most bytes the file may have; a larger file is refused before it is read.
        root: the folder the file must resolve inside (a pool's folder), or ``None``.
        valid: what the file should be, for messages.

    Raises:
        ZooError: in one line starting with ``path``: missing, outside ``root``, not a regular file
            (a folder, FIFO, device, socket), larger than ``limit``, or unreadable.
    """
    path = Path(path)
    real = path.resolve()
    if root is not None:
        real_root = Path(root).resolve()
        if real_root not in real.parents:
            raise ZooError(
                f"{path} leads outside the folder {root}, through a symlink to {real}; valid: {valid}"
            )
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOFOLLOW", 0)  # a FIFO never blocks
    try:
        fd = os.open(real, flags)
    except FileNotFoundError:
        raise ZooError(f"{path} is missing") from None
    except OSError as e:
        raise ZooError(f"{path} is unreadable ({e.strerror or e}); valid: {valid}") from None
    try:
        st = os.fstat(fd)  # of what was opened: a swap after the checks above cannot pass it
        for test, kind in _KINDS:
            if test(st.st_mode):
                raise ZooError(f"{path} is {kind}; valid: {valid}")
        if st.st_size > limit:
            raise ZooError(f"{path} has {st.st_size:,} bytes; valid: at most {limit:,}")
        digest, chunks, size = hashlib.sha256(), [], 0
        while chunk := os.read(fd, min(_CHUNK, limit + 1 - size)):
            size += len(chunk)
            if size > limit:  # it grew while being read
                raise ZooError(f"{path} has more than {limit:,} bytes; valid: at most {limit:,}")
            digest.update(chunk)
            chunks.append(chunk)
    except OSError as e:
        raise ZooError(f"{path} is unreadable ({e.strerror or e}); valid: {valid}") from None
    finally:
        os.close(fd)
    return b"".join(chunks), digest.hexdigest()


def open_archive(data: bytes, path: Path) -> zipfile.ZipFile:
    """The zip archive ``data`` (the file ``path``), refused if a member could unpack to too much.

    Raises:
        ZooError: not a zip, more than :data:`MAX_MEMBERS` members, or a member that declares
            more than :data:`MAX_MEMBER_BYTES` unpacked bytes or :data:`MAX_PACK_RATIO` times its
            packed size (plus :data:`PACK_SLACK_BYTES`); the message names the member and its size.
    """
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
    except (zipfile.BadZipFile, zlib.error, ValueError, EOFError) as e:
        raise ZooError(f"checkpoint {path} is not a zip archive: {e}") from None
    infos = archive.infolist()
    if len(infos) > MAX_MEMBERS:
        raise ZooError(f"checkpoint {path} has {len(infos)} members; valid: at most {MAX_MEMBERS}")
    for info in infos:
        bound = min(MAX_MEMBER_BYTES, MAX_PACK_RATIO * info.compress_size + PACK_SLACK_BYTES)
        if info.file_size > bound:
            raise ZooError(
                f"checkpoint {path}: its member {info.filename!r} unpacks to {info.file_size:,} bytes from "
                f"{info.compress_size:,}; valid: at most {bound:,} (an archive bomb is never unpacked)"
            )
    return archive


def read_member(archive: zipfile.ZipFile, name: str, path: Path) -> bytes:
    """The unpacked bytes of member ``name`` (bounded by :func:`open_archive`'s checks).

    Raises:
        ZooError: no such member, or its packed data is damaged (bad CRC, bad deflate stream).
    """
    try:
        return archive.read(name)
    except KeyError:
        raise ZooError(f"checkpoint {path} has no {name}; is it an SB3 model.save archive?") from None
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError, RuntimeError) as e:
        raise ZooError(f"checkpoint {path}: its member {name!r} is damaged: {e}") from None


def stored_size(data: bytes, path: Path, name: str) -> int:
    """Unpacked bytes the archive member ``name`` declares."""
    with open_archive(data, path) as archive:
        try:
            return archive.getinfo(name).file_size
        except KeyError:
            raise ZooError(f"checkpoint {path} has no {name}; is it an SB3 model.save archive?") from None


def load_tensors(archive: zipfile.ZipFile, name: str, path: Path, device: Any) -> Any:
    """The tensors of the member ``name`` (``torch.load(weights_only=True)``: pickles are never run)."""
    raw = read_member(archive, name, path)
    try:
        return th.load(io.BytesIO(raw), map_location=device, weights_only=True)
    except pickle.UnpicklingError as e:  # weights_only met a pickled object: refused, and so stays
        found = re.search(r"Unsupported global: GLOBAL ([\w.]+)", str(e))
        what = f"a pickled {found.group(1)}" if found else "pickled objects"
        raise ZooError(
            f"checkpoint {path}: {name} holds {what} besides tensors and is not loaded (pickles are never "
            "run); re-save the model with SB3 from Python you trust"
        ) from None
    except Exception as e:  # anything else weights_only refuses, or a damaged file
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ZooError(f"checkpoint {path}: {name} cannot be read as plain tensors: {first}") from None
