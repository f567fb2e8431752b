"""The model pool ("zoo"): snapshots of each role's policy, saved during self-play and sampled as opponents.

Layout of a pool at ``zoo/<name>/``::

    manifest.json                                   # every entry, rewritten atomically
    tracker/tracker-0000050000-1a2b3c4d5e6f.zip     # SB3 ``model.save`` archives
    target/...
    distractor/...

The manifest is the only index: a checkpoint exists for the pool when, and only when, the manifest
lists it. Files are written to a temporary name, hashed, moved into place, and only then listed
(temp file + ``os.replace`` for the manifest too), so a crash at any point leaves a valid manifest
that lists nothing missing; what it leaves behind are unlisted files, which every query ignores and
:meth:`Zoo.clean` deletes. File names carry the first 12 hex digits of their sha256, so replacing an
entry never overwrites a listed file.

Entries know the run that wrote them (``Entry.run``, a run id of :mod:`sb3_avt.common.run_state`;
empty for entries written before runs had ids, or by API calls without a ``run``): a run never
replaces or removes an entry of another run (:meth:`Zoo.add` and :meth:`Zoo.remove` refuse), and
:meth:`Zoo.free_step` finds the step at which a run can add without doing so.

A pool reads, writes and deletes only inside its own folder: every path goes through
:func:`pool_path`, which refuses absolute paths, ``..`` and folders that resolve (symlinks followed)
outside it, so a tampered manifest or a symlinked role folder cannot make it touch other files.

Loading never unpickles (STYLE 6): the model is rebuilt from the manifest's class import paths,
hyper-parameters and spaces, and only the archive's ``*.pth`` tensors are read, with
``torch.load(weights_only=True)``. Classes are imported only from an allow-list: algorithms
(``BaseAlgorithm`` subclasses) from :data:`DEFAULT_ALGORITHMS`, from this package (``sb3_avt.*``)
or given to :func:`register_algorithm`; policies (``BasePolicy`` subclasses) and classes inside
``policy_kwargs`` (``nn.Module`` or ``Optimizer`` subclasses) from the modules in
:data:`TRUSTED_MODULES` or given to :func:`register_class`. Registration is per process: call it at import
time of the module that defines the class.

Example:
    >>> zoo = Zoo.create("zoo/run1")
    >>> entry = zoo.add("target", model, step=50_000, metrics={"ep_rew_mean": -120.0})
    >>> opponent = zoo.load_policy(zoo.sample("target", rng, strategy="mostly_latest"))
    >>> learner = zoo.load(zoo.latest("tracker"), env=env, learning_rate=5e-4)  # fine-tune
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import inspect
import json
import os
import time
import uuid
import warnings
from collections import OrderedDict
from collections.abc import Iterator, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.save_util import recursive_getattr, recursive_setattr

from sb3_avt.envs.single_agent import ROLES
from sb3_avt.pool.files import MAX_FILE_BYTES, read_regular
from sb3_avt.pool.files import load_tensors as _load_tensors
from sb3_avt.pool.files import open_archive as _archive
from sb3_avt.pool.files import stored_size as _stored_size
from sb3_avt.pool.leftovers import TMP_PREFIX as _TMP_PREFIX
from sb3_avt.pool.leftovers import Leftovers, find_leftovers
from sb3_avt.pool.zoo_format import (  # noqa: F401 - re-exported
    DEFAULT_ALGORITHMS,
    FIRST_PARTY,
    TRUSTED_MODULES,
    ZooError,
    _hyperparameters,
    _import,
    _jsonable,
    _resolve,
    _versions,
    check_entry,
    check_manifest,
    check_policy_size,
    class_path,
    decode_kwargs,
    encode_kwargs,
    policy_bytes,
    register_algorithm,
    register_class,
    space_compatible,
    space_from_json,
    space_to_json,
)

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: single writer per pool
    fcntl = None  # type: ignore[assignment]

MANIFEST = "manifest.json"
FORMAT = "sb3_avt.zoo"
FORMAT_VERSION = 1
STRATEGIES = ("latest", "uniform", "mostly_latest")
DEFAULT_P_LATEST = 0.5
#: Most bytes of a manifest (an entry takes about 3 kB; the largest shipped manifest has 100 kB).
MAX_MANIFEST_BYTES = 64 * 2**20


@dataclasses.dataclass(frozen=True)
class Entry:
    """One checkpoint as the manifest lists it (``file`` is relative to the pool folder)."""

    role: str
    step: int
    file: str
    sha256: str
    algorithm: str
    policy: str
    policy_kwargs: dict[str, Any]
    algorithm_kwargs: dict[str, Any]
    observation_space: dict[str, Any]
    action_space: dict[str, Any]
    metrics: dict[str, Any]
    config: Any
    created: str
    versions: dict[str, str]
    run: str = ""  # the run id of the run that wrote it ("": unknown, e.g. an older pool)
    size: int = 0  # bytes of the file (0: unknown, an older pool: at most MAX_FILE_BYTES are read)

    @property
    def max_bytes(self) -> int:
        """Most bytes its file may have: its recorded size, or :data:`MAX_FILE_BYTES` if unknown."""
        return self.size or MAX_FILE_BYTES

    @property
    def key(self) -> tuple[str, int]:
        return self.role, self.step

    @classmethod
    def from_json(cls, d: Mapping[str, Any], where: str) -> Entry:
        """The entry of a manifest's JSON object ``d``, checked (:func:`check_entry`); ``where`` names it."""
        check_entry(d, where)
        return cls(**{f.name: d[f.name] for f in dataclasses.fields(cls) if f.name in d})


def pool_path(root: Path, rel: str | os.PathLike, folder: bool = False) -> Path:
    """``root / rel``, checked to stay inside the pool folder ``root``: every pool path goes through here.

    Args:
        root: the pool folder.
        rel: a path relative to it (a manifest entry's ``file``, a role folder, a temporary file).
        folder: ``rel`` names a folder the pool writes into, so the folder itself must resolve inside
            ``root``; otherwise its parent must (the entry itself may be a symlink: deleting it
            removes the link, never what it points to).

    Raises:
        ZooError: ``rel`` is empty, absolute or has ``..``, or a symlink leads it out of ``root``.
    """
    if not isinstance(rel, str | os.PathLike):
        raise ZooError(f"pool {root}: a file path must be a string, got {rel!r}")
    rel = Path(rel)
    if not rel.parts or rel.is_absolute() or ".." in rel.parts:
        raise ZooError(f"pool {root}: {str(rel)!r} is outside the pool folder (absolute or with '..')")
    path = root / rel
    real, real_root = (path if folder else path.parent).resolve(), root.resolve()
    if real != real_root and real_root not in real.parents:
        raise ZooError(
            f"pool {root}: {str(rel)!r} leads outside the pool folder, through a symlink to {real}"
        )
    return path


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _fsync(path: Path, data: bytes | None = None) -> None:
    """Write ``data`` (if given) and flush the file to disk, so a later ``os.replace`` publishes it whole."""
    with open(path, "r+b" if data is None else "wb") as f:
        if data is not None:
            f.write(data)
        f.flush()
        os.fsync(f.fileno())


def _write_manifest(root: Path, header: Mapping[str, Any], entries: list[Entry]) -> None:
    """Replace the manifest atomically: readers see the old or the new one, never a partial file."""
    entries = sorted(entries, key=lambda e: (ROLES.index(e.role), e.step))
    text = json.dumps(
        {**header, "entries": [dataclasses.asdict(e) for e in entries]}, indent=1, allow_nan=False
    )
    tmp = pool_path(root, f"{_TMP_PREFIX}{uuid.uuid4().hex}.json")
    try:
        _fsync(tmp, text.encode())
        os.replace(tmp, pool_path(root, MANIFEST))
    finally:
        tmp.unlink(missing_ok=True)


def _refuse_unlisted_checkpoints(root: Path) -> None:
    """Refuse to start a pool in a folder whose role folders hold files: its manifest was lost, and an
    empty one would silently unlist (and :meth:`Zoo.clean` would then delete) every checkpoint."""
    found = [p for role in ROLES if (root / role).is_dir() for p in (root / role).iterdir() if p.is_file()]
    if found:
        raise ZooError(
            f"{root} has no {MANIFEST} but holds {len(found)} checkpoint files (e.g. "
            f"{found[0].relative_to(root)}): its manifest is missing; restore it, or move the files away "
            "to start a new pool there"
        )


@contextlib.contextmanager
def _lock(root: Path) -> Iterator[None]:
    """Serialise writers of one pool across processes (POSIX ``flock`` on ``root/.lock``)."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_APPEND | getattr(os, "O_NOFOLLOW", 0)  # never a symlink's target
    try:
        fd = os.open(pool_path(root, ".lock"), flags, 0o644)
    except OSError as e:
        raise ZooError(f"cannot lock pool {root}: {e}") from e
    with os.fdopen(fd, "a") as f:
        if fcntl is not None:
            fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            if fcntl is not None:
                fcntl.flock(f, fcntl.LOCK_UN)


class Zoo:
    """An on-disk pool of SB3 checkpoints per role with a JSON manifest.

    Args:
        path: the pool folder ``zoo/<name>``; it must hold a manifest (use :meth:`create` for a new one).
        cache_size: how many policies :meth:`load_policy` keeps (least recently used go first); 0: none.
    """

    def __init__(self, path: str | os.PathLike, cache_size: int = 16) -> None:
        self.root = Path(path)
        self.manifest_path = self.root / MANIFEST
        if not self.manifest_path.is_file():
            raise ZooError(
                f"no pool at {self.root}: {self.manifest_path} is missing; make one with Zoo.create(path)"
            )
        if cache_size < 0:
            raise ValueError(f"cache_size must be >= 0, got {cache_size}")
        self.cache_size = cache_size
        self._cache: OrderedDict[tuple[str, str, str], BasePolicy] = OrderedDict()
        self._reported: set[Path] = set()  # unknown files a warning named already
        self._stamp: tuple[int, int, int] | None = None
        self._entries: list[Entry] = []
        self._header: dict[str, Any] = {}
        self._refresh()

    @classmethod
    def create(cls, path: str | os.PathLike, exist_ok: bool = True, cache_size: int = 16) -> Zoo:
        """Open the pool at ``path``, making the folder and an empty manifest if there is none."""
        root = Path(path)
        if (root / MANIFEST).is_file():
            if not exist_ok:
                raise ZooError(f"a pool already exists at {root}")
            return cls(root, cache_size)
        if root.exists() and not root.is_dir():
            raise ZooError(f"pool path {root} is a file; valid: a folder (new or holding a pool)")
        _refuse_unlisted_checkpoints(root)
        root.mkdir(parents=True, exist_ok=True)
        header = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "name": root.name,
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
        }
        with _lock(root):
            if not (root / MANIFEST).is_file():
                _write_manifest(root, header, [])
        return cls(root, cache_size)

    @classmethod
    def open(cls, path: str | os.PathLike, cache_size: int = 16) -> Zoo:
        """Open an existing pool (the same as ``Zoo(path)``)."""
        return cls(path, cache_size)

    # ------------------------------------------------------------------ manifest
    def _refresh(self) -> None:
        """Re-read the manifest if another process (or this one) replaced it."""
        try:
            st = self.manifest_path.stat()
        except FileNotFoundError:
            raise ZooError(f"manifest {self.manifest_path} has disappeared") from None
        stamp = (st.st_ino, st.st_mtime_ns, st.st_size)
        if stamp == self._stamp:
            return
        raw, _ = read_regular(self.manifest_path, MAX_MANIFEST_BYTES, root=self.root)
        try:
            data = json.loads(raw)
        except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as e:
            raise ZooError(f"manifest {self.manifest_path} is unreadable: {e}") from e
        names = [f.name for f in dataclasses.fields(Entry)]
        entries = check_manifest(data, str(self.manifest_path), FORMAT, FORMAT_VERSION)
        self._entries = sorted(
            (Entry(**{n: e[n] for n in names if n in e}) for e in entries), key=lambda e: e.step
        )
        self._header = {k: v for k, v in data.items() if k != "entries"}
        self._stamp = stamp

    def _write_manifest(self, entries: list[Entry]) -> None:
        _write_manifest(self.root, self._header, entries)

    # ------------------------------------------------------------------ queries
    @property
    def name(self) -> str:
        return str(self._header.get("name", self.root.name))

    def entries(self, role: str | None = None) -> list[Entry]:
        """Listed entries of ``role`` (all roles if None), sorted by step."""
        if role is not None:
            _check_role(role)
        self._refresh()
        return [e for e in self._entries if role is None or e.role == role]

    def __len__(self) -> int:
        return len(self.entries())

    def runs(self) -> dict[str, int]:
        """Entries per run id (``""``: entries of unknown runs, e.g. written before runs had ids)."""
        counts: dict[str, int] = {}
        for e in self.entries():
            counts[e.run] = counts.get(e.run, 0) + 1
        return counts

    @property
    def owner(self) -> str:
        """The run id of the run that claimed this pool as its own (:meth:`claim`; ``""``: none)."""
        self._refresh()
        return str(self._header.get("owner", ""))

    def claim(self, run: str, share: bool = False, how: str = "", resume: bool = False) -> None:
        """Check that the run ``run`` may write into this pool, and (without ``share``) claim it as
        the run's own, in one step under the pool's lock: of two fresh runs started at the same moment
        into one new pool, the second is refused.

        Without ``share`` the pool must be claimed by no other run, and a fresh run's pool must hold
        no entry of another run (a run's snapshots are its opponents: two runs in one pool would train
        against each other's); a resumed run (``resume``) checks only the claim. ``how`` is appended
        to the message (e.g. how to choose another pool or to share this one).

        Raises:
            ValueError: in one line, naming the other runs (and their entry counts) or the owner.
        """
        how = f": {how}" if how else ""
        with _lock(self.root):
            self._stamp = None
            others = {r: n for r, n in self.runs().items() if r != run}
            if share:
                return
            if others and not resume:
                listed = ", ".join(f"{_run_name(r)}: {n}" for r, n in sorted(others.items()))
                raise ValueError(
                    f"pool {self.root} holds entries of other runs ({listed}); a fresh run writes into a "
                    f"pool of its own{how}"
                )
            owner = self._header.get("owner", "")
            if owner and owner != run:
                raise ValueError(
                    f"pool {self.root} is claimed by run {owner} (started into it before this run); "
                    f"run {run or '(without an id)'} writes into a pool of its own{how}"
                )
            if run and not owner:
                self._header["owner"] = run
                self._write_manifest(self._entries)
                self._stamp = None

    def release(self, run: str) -> None:
        """Undo ``run``'s :meth:`claim` while the pool holds none of its entries (a run refused after
        it claimed the pool, before it wrote anything), so the next run can have the pool."""
        with _lock(self.root):
            self._stamp = None
            if self.owner == run and run not in self.runs():
                del self._header["owner"]
                self._write_manifest(self._entries)
                self._stamp = None

    def free_step(self, roles: str | tuple[str, ...] | list[str], step: int, run: str) -> int:
        """The smallest step ``>= step`` at which ``run`` can add every role of ``roles`` without
        replacing another run's entry (its own entries there may be replaced, e.g. on resume)."""
        roles = (roles,) if isinstance(roles, str) else tuple(roles)
        taken = {e.step for e in self.entries() if e.role in roles and e.run != run}
        while step in taken:
            step += 1
        return step

    def get(self, role: str, step: int) -> Entry:
        """The entry of ``role`` at ``step``."""
        for e in self.entries(role):
            if e.step == step:
                return e
        raise ZooError(
            f"pool {self.root} has no {role!r} checkpoint at step {step}; "
            f"steps: {[e.step for e in self.entries(role)]}"
        )

    def latest(self, role: str) -> Entry:
        """The entry of ``role`` with the largest step."""
        return self._non_empty(role)[-1]

    def _non_empty(self, role: str) -> list[Entry]:
        entries = self.entries(role)
        if not entries:
            raise ZooError(
                f"pool {self.root} has no {role!r} checkpoints; fill it with zoo.add({role!r}, model, step) "
                "(the self-play stage snapshots each role every few interactions)"
            )
        return entries

    def sample(
        self,
        role: str,
        rng: np.random.Generator,
        strategy: str = "mostly_latest",
        p_latest: float = DEFAULT_P_LATEST,
    ) -> Entry:
        """Pick an opponent checkpoint of ``role``.

        Args:
            role: ``"tracker"``, ``"target"`` or ``"distractor"``.
            rng: the only source of randomness.
            strategy: ``"latest"``; ``"uniform"`` over every entry; ``"mostly_latest"``: the latest with
                probability ``p_latest``, otherwise uniform over the older entries (so the latest has
                probability exactly ``p_latest`` when there are older ones). The default follows the
                reference, which plays the newest opponents more often than old ones.
            p_latest: see ``strategy`` (default 0.5).
        """
        if strategy not in STRATEGIES:
            raise ValueError(f"unknown strategy {strategy!r}; valid: {list(STRATEGIES)}")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        if not 0.0 <= p_latest <= 1.0:
            raise ValueError(f"p_latest must be in [0, 1], got {p_latest}")
        entries = self._non_empty(role)
        if strategy == "latest":
            return entries[-1]
        if strategy == "uniform":
            return entries[int(rng.integers(len(entries)))]
        if len(entries) == 1 or rng.random() < p_latest:
            return entries[-1]
        return entries[int(rng.integers(len(entries) - 1))]

    # ------------------------------------------------------------------ writing
    def add(
        self,
        role: str,
        model: BaseAlgorithm,
        step: int,
        metrics: Mapping[str, Any] | None = None,
        config: Any = None,
        if_exists: str = "replace",
        optimizer: bool = True,
        run: str | None = None,
    ) -> Entry:
        """Snapshot ``model`` as the ``role`` checkpoint at ``step`` interactions.

        Args:
            role: ``"tracker"``, ``"target"`` or ``"distractor"``.
            model: an SB3 / sb3-contrib algorithm of an allow-listed class.
            step: interactions when saved (an int >= 0); with ``role`` it names the entry.
            metrics: training metrics (a JSON-able dict) to keep with the entry.
            config: the config it was trained with (a dict or dataclass), if any.
            if_exists: when ``(role, step)`` is already listed: ``"replace"`` (the default, so a run
                resumed from an older checkpoint overwrites what it re-trains), ``"skip"`` (keep the
                old entry and return it) or ``"error"``.
            optimizer: also save the optimizer state; opponent snapshots leave it out (a third of
                the size), and :meth:`load` then starts a fresh optimizer.
            run: the id of the run that writes it, kept in the entry; with a ``run``, an entry of
                another run at ``(role, step)`` is never replaced (``ZooError``; see :meth:`free_step`).
        """
        _check_role(role)
        if isinstance(step, bool) or not isinstance(step, int | np.integer) or step < 0:
            raise ValueError(f"step must be an int >= 0, got {step!r}")
        if if_exists not in ("replace", "skip", "error"):
            raise ValueError(f"if_exists must be 'replace', 'skip' or 'error', got {if_exists!r}")
        if not isinstance(model, BaseAlgorithm):
            raise TypeError(f"model must be an SB3 algorithm (BaseAlgorithm), got {type(model).__name__}")
        step = int(step)
        algorithm = class_path(type(model))
        _resolve(algorithm, "algorithm", f"zoo.add({role!r}, step={step})")
        policy = class_path(model.policy_class)
        _resolve(policy, "policy", f"zoo.add({role!r}, step={step})")
        fields = dict(
            role=role,
            step=step,
            algorithm=algorithm,
            policy=policy,
            policy_kwargs=encode_kwargs(dict(model.policy_kwargs)),
            algorithm_kwargs=_hyperparameters(model),
            observation_space=space_to_json(model.observation_space),
            action_space=space_to_json(model.action_space),
            metrics=_jsonable(dict(metrics or {}), "metrics"),
            config=_jsonable(config, "config"),
            versions=_versions(),
        )
        for side in ("observation", "action"):
            if space_from_json(fields[f"{side}_space"]) != getattr(model, f"{side}_space"):
                raise ZooError(
                    f"the model's {side} space {getattr(model, f'{side}_space')} does not survive JSON"
                )
        folder = pool_path(self.root, role, folder=True)
        folder.mkdir(exist_ok=True)
        with _lock(self.root):
            self._stamp = None
            self._sweep()
            old = next((e for e in self._entries if e.key == (role, step)), None)
            if old is not None and if_exists == "skip":
                return old
            if old is not None and if_exists == "error":
                raise ZooError(f"pool {self.root} already lists {role!r} at step {step} ({old.file})")
            if old is not None and run is not None and old.run != run:
                raise ZooError(
                    f"pool {self.root}: {role!r} at step {step} was written by {_run_name(old.run)}, not by "
                    f"this run ({run}); a run never replaces another run's entry (Zoo.free_step finds a free step)"
                )
            tmp = pool_path(self.root, f"{role}/{_TMP_PREFIX}{uuid.uuid4().hex}.zip")
            final: Path | None = None
            try:
                _save(model, tmp, optimizer)
                _fsync(tmp)
                sha, size = _sha256(tmp.read_bytes()), tmp.stat().st_size
                final = pool_path(self.root, f"{role}/{role}-{step:010d}-{sha[:12]}.zip")
                os.replace(tmp, final)
                entry = Entry(
                    file=final.relative_to(self.root).as_posix(),
                    sha256=sha,
                    created=datetime.now(UTC).isoformat(timespec="seconds"),
                    run=run or "",
                    size=size,
                    **fields,
                )
                kept = [e for e in self._entries if e.key != entry.key]
                self._write_manifest([*kept, entry])
            except BaseException:
                tmp.unlink(missing_ok=True)
                if final is not None and (old is None or old.file != final.relative_to(self.root).as_posix()):
                    final.unlink(missing_ok=True)
                raise
            if old is not None and old.file != entry.file:
                self._delete(old, [*kept, entry])
            self._refresh()
        return entry

    def copy_from(self, source: Zoo, entry: Entry) -> Entry:
        """List ``source``'s ``entry`` in this pool too: its file copied byte for byte (checked against
        the source manifest's sha256) and its manifest record kept, run id, metrics and config included.
        The entry must pass every check of :meth:`verify` first, so a refused entry is never listed.

        This is how a checkpoint trained into a scratch copy of a pool (a candidate, e.g. one lever of
        issue 14) is shipped into the pool it belongs in without being re-saved. Refused (``ZooError``)
        when this pool already lists ``(entry.role, entry.step)``: an entry is never replaced this way.
        """
        data = source._verified(entry)  # every check of verify(), before anything is written here
        folder = pool_path(self.root, entry.role, folder=True)
        folder.mkdir(exist_ok=True)
        with _lock(self.root):
            self._stamp = None
            self._sweep()
            old = next((e for e in self._entries if e.key == entry.key), None)
            if old is not None:
                raise ZooError(
                    f"pool {self.root} already lists {entry.role!r} at step {entry.step} ({old.file}); "
                    "copy_from never replaces an entry"
                )
            final = pool_path(
                self.root, f"{entry.role}/{entry.role}-{entry.step:010d}-{entry.sha256[:12]}.zip"
            )
            tmp = pool_path(self.root, f"{entry.role}/{_TMP_PREFIX}{uuid.uuid4().hex}.zip")
            try:
                _fsync(tmp, data)
                os.replace(tmp, final)
                copied = dataclasses.replace(
                    entry, file=final.relative_to(self.root).as_posix(), size=len(data)
                )
                self._write_manifest([*self._entries, copied])
            except BaseException:
                tmp.unlink(missing_ok=True)
                final.unlink(missing_ok=True)
                raise
            self._refresh()
        return copied

    def remove(self, role: str, step: int, run: str | None = None) -> None:
        """Unlist the entry of ``role`` at ``step`` and delete its file.

        An entry whose file is outside the pool folder (see :func:`pool_path`) is unlisted with a
        warning and its file left alone. With a ``run`` id, an entry another run wrote is refused
        (``ZooError``).
        """
        with _lock(self.root):
            self._stamp = None
            entry = self.get(role, step)
            if run is not None and entry.run != run:
                raise ZooError(
                    f"pool {self.root}: {role!r} at step {step} was written by {_run_name(entry.run)}, not by "
                    f"this run ({run}); a run never removes another run's entry"
                )
            kept = [e for e in self._entries if e.key != entry.key]
            self._write_manifest(kept)
            self._delete(entry, kept)
            self._refresh()

    def _delete(self, entry: Entry, kept: list[Entry]) -> None:
        """Delete an unlisted entry's file, unless it is outside the pool folder (then warn) or an
        entry of ``kept`` (the entries still listed) lists the same file."""
        try:
            path = self.path_of(entry)
        except ZooError as e:
            warnings.warn(f"{e}: unlisted, its file left alone", UserWarning, stacklevel=3)
            return
        real = path.resolve()
        if any((self.root / e.file).resolve() == real for e in kept):
            return  # another entry lists it too (a hand-edited manifest): it stays
        path.unlink(missing_ok=True)

    def clean(self) -> list[Path]:
        """Delete files no entry lists (temp files and leftovers of interrupted adds); returns them.

        A role folder that is a symlink out of the pool folder is skipped with a warning.
        """
        with _lock(self.root):
            self._stamp = None
            listed = {self.root / e.file for e in self.entries()}
            orphans = [p for p in self.root.glob(f"{_TMP_PREFIX}*") if p.is_file()]
            for folder in self._folders("clean()"):
                orphans += [p for p in folder.glob("*") if p.is_file() and p not in listed]
            for p in orphans:
                pool_path(self.root, p.relative_to(self.root)).unlink(missing_ok=True)
        return orphans

    def _folders(self, who: str) -> list[Path]:
        """The role folders there are, each checked to lie inside the pool (else skipped, with a warning)."""
        folders = []
        for role in ROLES:
            try:
                folder = pool_path(self.root, role, folder=True)
            except ZooError as e:
                warnings.warn(f"{e}: {who} skips it", UserWarning, stacklevel=3)
                continue
            if folder.is_dir():
                folders.append(folder)
        return folders

    def _leftovers(self) -> Leftovers:
        """What interrupted writes left (:mod:`~sb3_avt.pool.leftovers`); under the lock, every
        temporary file is a dead writer's (a live one writes its own only after taking the lock)."""
        listed = {self.root / e.file for e in self.entries()}
        return find_leftovers(self.root, self._folders("the search for leftovers"), listed, time.time_ns())

    def _sweep(self) -> None:
        """Before a write, under the lock: delete what a killed writer left (its temporary files and
        the checkpoints it never listed), and warn once about files no entry lists. A listed file
        is never touched."""
        found = self._leftovers()
        for path in (*found.temporary, *found.orphans):
            pool_path(self.root, path.relative_to(self.root)).unlink(missing_ok=True)
        new = set(found.unknown) - self._reported
        self._reported |= new
        if found.temporary or found.orphans or new:
            warnings.warn(found.describe(self.root, removed=True), UserWarning, stacklevel=3)

    def verify(
        self,
        raise_errors: bool = True,
        expect: Mapping[str, tuple[spaces.Space | None, spaces.Space | None]] | None = None,
    ) -> list[str]:
        """Check the whole pool before it is used; returns the problems found, one line per bad entry.

        Every listed file must be inside the pool folder, exist, be a file and match its hash; its
        classes must be allow-listed, its description must rebuild (counted on torch's meta device,
        nothing allocated) a policy of about the size its ``policy.pth`` holds. Training and
        evaluation call this first, so one bad entry deep in a pool cannot stop a run midway.

        Args:
            raise_errors: raise on a problem, instead of only returning them.
            expect: per role, the observation and action spaces (``None``: any) an entry of that
                role must have to be built for the game (e.g. :func:`~sb3_avt.envs.observations.game_spaces`).

        Raises:
            ZooError: in one line listing every problem, when there are some and ``raise_errors``.
        """
        problems = []
        for entry in self.entries():
            try:
                self._verified(entry)
                if expect is not None and entry.role in expect:
                    self._spaces(entry, *expect[entry.role], what="the game's (valid)")
            except ZooError as e:
                problems.append(str(e))
        if problems and raise_errors:
            raise ZooError(f"pool {self.root} has {len(problems)} bad entries: " + "; ".join(problems))
        found = self._leftovers()
        if found:  # the next writer removes what an interrupted write left; unknown files stay
            warnings.warn(found.describe(self.root, removed=False), UserWarning, stacklevel=2)
        return problems

    def _verified(self, entry: Entry) -> bytes:
        """The bytes of ``entry``'s file, after every check of :meth:`verify` passed for it."""
        data = self._read(entry)
        _resolve(entry.algorithm, "algorithm", str(self.path_of(entry)))
        policy_cls, kwargs = self._policy_spec(entry)
        obs, act = self._spaces(entry, None, None)
        self._check_size(entry, data, policy_cls, kwargs, obs, act)
        return data

    def _check_size(
        self,
        entry: Entry,
        data: bytes,
        policy_cls: type[BasePolicy],
        kwargs: Mapping[str, Any],
        obs: spaces.Space,
        act: spaces.Space,
    ) -> None:
        """Refuse an entry whose description builds a policy far larger than its ``policy.pth``."""
        path = self.path_of(entry)
        kwargs = _with_sde(policy_cls, kwargs, bool(entry.algorithm_kwargs.get("use_sde", False)))
        check_policy_size(
            policy_bytes(policy_cls, obs, act, kwargs),
            _stored_size(data, path, "policy.pth"),
            path,
            policy_cls.__name__,
            f"the manifest's entry ({entry.role!r} at step {entry.step})",
        )

    # ------------------------------------------------------------------ loading
    def path_of(self, entry: Entry) -> Path:
        """Path of an entry's file; refuses paths that leave the pool folder (:func:`pool_path`)."""
        try:
            return pool_path(self.root, entry.file)
        except ZooError as e:
            raise ZooError(
                f"{e}; {self.manifest_path} lists it as {entry.role!r} at step {entry.step}"
            ) from None

    def _read(self, entry: Entry) -> bytes:
        """The bytes of ``entry``'s file: a regular file inside the pool folder, of at most the
        recorded size (:func:`~sb3_avt.pool.files.read_regular`), whose sha256 is the recorded one."""
        path = self.path_of(entry)
        try:
            data, sha = read_regular(
                path, entry.max_bytes, self.root, "an SB3 .zip file inside the pool folder"
            )
        except ZooError as e:
            raise ZooError(
                f"checkpoint {path} listed in {self.manifest_path} as {entry.role!r} at step {entry.step} "
                + str(e).removeprefix(str(path)).strip()
            ) from None
        if sha != entry.sha256:
            raise ZooError(
                f"checkpoint {path} is corrupt: its sha256 is {sha}, the manifest records {entry.sha256}"
            )
        return data

    def spaces(self, entry: Entry) -> tuple[spaces.Space, spaces.Space]:
        """The observation and action spaces ``entry`` was saved with, read from the manifest
        (no checkpoint is loaded).

        Raises:
            ZooError: the manifest's description of them is bad.
        """
        return self._spaces(entry, None, None)

    def _spaces(
        self,
        entry: Entry,
        expect_obs: spaces.Space | None,
        expect_act: spaces.Space | None,
        what: str = "expected",
    ) -> tuple[spaces.Space, spaces.Space]:
        where = self.path_of(entry)
        try:
            obs, act = space_from_json(entry.observation_space), space_from_json(entry.action_space)
        except (KeyError, TypeError, ValueError) as e:
            raise ZooError(f"checkpoint {where}: bad space description in the manifest: {e}") from e
        for side, saved, expected in (("observation", obs, expect_obs), ("action", act, expect_act)):
            if expected is not None and not space_compatible(saved, expected):
                raise ZooError(
                    f"checkpoint {where} has {side} space {saved}, but {expected} is {what}; "
                    f"the manifest lists it as {entry.role!r} at step {entry.step}"
                )
        return obs, act

    def _policy_spec(self, entry: Entry) -> tuple[type[BasePolicy], dict[str, Any]]:
        where = str(self.path_of(entry))
        policy_cls = _resolve(entry.policy, "policy", where)
        kwargs = decode_kwargs(entry.policy_kwargs, f"{where} policy_kwargs")
        if not isinstance(kwargs, dict):
            raise ZooError(f"{where}: policy_kwargs must be a dict, got {kwargs!r}")
        return policy_cls, kwargs

    def load(
        self,
        entry: Entry,
        device: th.device | str = "cpu",
        env: Any = None,
        expect_observation_space: spaces.Space | None = None,
        expect_action_space: spaces.Space | None = None,
        load_optimizer: bool = True,
        **overrides: Any,
    ) -> BaseAlgorithm:
        """Rebuild the full algorithm of ``entry`` (for further training or as a learner's start).

        Args:
            entry: a listed entry.
            device: where to put the networks.
            env: an env (or VecEnv) to attach; its spaces must equal the checkpoint's.
            expect_observation_space, expect_action_space: refuse a checkpoint of other spaces.
            load_optimizer: also restore the optimizer state (Adam moments).
            **overrides: constructor arguments replacing the stored ones (e.g. ``learning_rate=5e-4``).
                Schedules other than constants are not stored: pass them here again.

        Note:
            ``num_timesteps`` starts at 0; the entry's ``step`` says where the snapshot was taken.
        """
        path = self.path_of(entry)
        data = self._read(entry)
        algo_cls = _resolve(entry.algorithm, "algorithm", str(path))
        policy_cls, policy_kwargs = self._policy_spec(entry)
        obs, act = self._spaces(entry, expect_observation_space, expect_action_space)
        kwargs = {**decode_kwargs(entry.algorithm_kwargs, f"{path} algorithm_kwargs"), **overrides}
        self._check_size(entry, data, policy_cls, policy_kwargs, obs, act)
        try:
            if env is not None:
                env = algo_cls._wrap_env(env)
                self._spaces(entry, env.observation_space, env.action_space, what="the env's")
                model = algo_cls(policy_cls, env, policy_kwargs=policy_kwargs, device=device, **kwargs)
            else:
                model = algo_cls(
                    policy_cls,
                    None,
                    policy_kwargs=policy_kwargs,
                    device=device,
                    _init_setup_model=False,
                    **kwargs,
                )
                model.observation_space, model.action_space, model.n_envs = obs, act, 1
                model._setup_model()
        except TypeError as e:
            raise ZooError(
                f"checkpoint {path}: cannot rebuild {entry.algorithm} from the manifest: {e}"
            ) from e
        modules, variables = model._get_torch_save_params()
        with _archive(data, path) as archive:
            for name in modules:
                if name.endswith("optimizer") and (
                    not load_optimizer or f"{name}.pth" not in archive.namelist()
                ):
                    continue  # not wanted, or a snapshot saved without it (``add(optimizer=False)``)
                state = _load_tensors(archive, f"{name}.pth", path, model.device)
                target = recursive_getattr(model, name)
                try:
                    if isinstance(target, th.optim.Optimizer):
                        target.load_state_dict(state)
                    else:
                        target.load_state_dict(state, strict=True)
                except (RuntimeError, ValueError, KeyError) as e:
                    raise ZooError(f"checkpoint {path}: {name}.pth does not fit {entry.policy}: {e}") from e
            if variables:
                tensors = _load_tensors(archive, "pytorch_variables.pth", path, model.device)
                for name in variables:
                    if tensors.get(name) is not None:
                        recursive_setattr(model, f"{name}.data", tensors[name].data)
        return model

    def load_policy(
        self,
        entry: Entry,
        device: th.device | str = "cpu",
        expect_observation_space: spaces.Space | None = None,
        expect_action_space: spaces.Space | None = None,
    ) -> BasePolicy:
        """The policy of ``entry`` alone, for inference (eval mode), cached: cheap to call every episode.

        The returned object is shared between calls with the same entry and device: do not train it
        (use :meth:`load`). It works with ``predict`` and :class:`~sb3_avt.common.actors.SB3Actor`.
        """
        self._spaces(entry, expect_observation_space, expect_action_space)
        key = (entry.file, entry.sha256, str(th.device(device)))
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        path = self.path_of(entry)
        data = self._read(entry)
        _resolve(entry.algorithm, "algorithm", str(path))
        policy_cls, kwargs = self._policy_spec(entry)
        obs, act = self._spaces(entry, None, None)
        use_sde = bool(entry.algorithm_kwargs.get("use_sde", False))
        policy = rebuild_policy(data, path, policy_cls, kwargs, obs, act, use_sde, device, "the manifest")
        if self.cache_size:
            self._cache[key] = policy
            while len(self._cache) > self.cache_size:
                self._cache.popitem(last=False)
        return policy


def _save(model: BaseAlgorithm, path: Path, optimizer: bool) -> None:
    """``model.save``, optionally without the optimizer state dicts.

    SB3's ``save`` has no switch for the optimizer; it asks ``_get_torch_save_params`` what to
    write, so that method is shadowed on the instance for the duration of the call.
    """
    if optimizer:
        model.save(path)
        return
    modules, variables = model._get_torch_save_params()
    kept = [m for m in modules if not m.endswith("optimizer")]
    model._get_torch_save_params = lambda: (kept, variables)  # type: ignore[method-assign]
    try:
        model.save(path)
    finally:
        del model._get_torch_save_params


def rebuild_policy(
    data: bytes,
    path: Path,
    policy_cls: type[BasePolicy],
    kwargs: Mapping[str, Any],
    observation_space: spaces.Space,
    action_space: spaces.Space,
    use_sde: bool,
    device: th.device | str,
    described_in: str,
) -> BasePolicy:
    """An inference policy (eval mode) of ``policy_cls`` with the ``policy.pth`` of the SB3 archive ``data``.

    Only the tensors are read (``weights_only``); the class, its arguments and the spaces come from
    the caller, who has taken them from an allow-listed description (``described_in``, for messages).
    """
    kwargs = _with_sde(policy_cls, kwargs, use_sde)
    name = f"{policy_cls.__module__}.{policy_cls.__qualname__}"
    stored = _stored_size(data, path, "policy.pth")
    check_policy_size(
        policy_bytes(policy_cls, observation_space, action_space, kwargs), stored, path, name, described_in
    )
    try:
        policy = policy_cls(observation_space, action_space, lambda _: 0.0, **kwargs)
    except TypeError as e:
        raise ZooError(f"checkpoint {path}: cannot rebuild {name} from {described_in}: {e}") from e
    with _archive(data, path) as archive:
        state = _load_tensors(archive, "policy.pth", path, "cpu")
    try:
        policy.load_state_dict(state, strict=True)
    except (RuntimeError, TypeError, AttributeError) as e:  # torch lists the mismatches over lines
        raise ZooError(
            f"checkpoint {path}: policy.pth does not fit {name}: {' '.join(str(e).split())}"
        ) from e
    policy = policy.to(device)
    # Eval mode only: requires_grad_(False) would switch torch's CPU RNN kernels and move outputs
    # by ~1e-8, so a frozen opponent would no longer act bit for bit as the saved learner did.
    policy.set_training_mode(False)
    return policy


def _with_sde(policy_cls: type[BasePolicy], kwargs: Mapping[str, Any], use_sde: bool) -> dict[str, Any]:
    kwargs = dict(kwargs)
    if "use_sde" in inspect.signature(policy_cls).parameters and "use_sde" not in kwargs:
        kwargs["use_sde"] = use_sde
    return kwargs


def _run_name(run: str) -> str:
    return f"run {run}" if run else "another run (an entry without a run id)"


def _check_role(role: str) -> None:
    if role not in ROLES:
        raise ValueError(f"unknown role {role!r}; valid: {list(ROLES)}")
