"""The results files of the project: one typed schema, versioned, written atomically, read back checked.

Every JSON file an evaluation, a tuner or the adversarial test writes is one of the documents
below. Each is a dataclass with ``to_dict`` / ``from_dict``; on disk it carries ``format_version``
and ``kind`` beside its fields:

=================  =====================================================  ==========================
kind               document                                                written by
=================  =====================================================  ==========================
``settings``       :class:`SettingsFile`: every episode of each setting    ``evaluate``
``table``          :class:`TableFile`: one summary row per setting          ``evaluate_tracker``,
                                                                           ``evaluate_meta``
``curriculum``     :class:`CurriculumFile`: rows per snapshot and tracker   ``evaluate_meta``
``adversarial``    :class:`AdversarialFile`: each tracker's seeds' curves   ``adversarial_test``
``gains``          :class:`GainsFile`: the box controller's tuned gains     ``baselines.tune``
``videos``         :class:`VideoIndex`: the failure videos of each setting  ``--videos``
=================  =====================================================  ==========================

:func:`read_document` reads any of them, checking the version and the kind. Files written before
the schema had a version (no ``format_version``, or a ``settings`` file without ``kind``) are read
as version 1 of the kind their layout shows, so every results folder of the project still reads;
nothing is rewritten on reading.

Example:
    >>> table = TableFile(rows={"Nav-0": {"AR": 250.0, "SR": 1.0}}, method="teacher", tracker="t.zip")
    >>> TableFile.from_dict(table.to_dict()) == table
    True
    >>> table.to_dict()["kind"], table.to_dict()["format_version"]
    ('table', 1)
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, TypeVar

from sb3_avt.common.config_io import write_atomic
from sb3_avt.common.file_lock import locked
from sb3_avt.measure.runner import EvaluationResult

#: The version of every results file this code writes (and the only one it reads).
FORMAT_VERSION = 1

Results = Mapping[str, EvaluationResult] | Mapping[str, Mapping[str, Any]] | Sequence[EvaluationResult]
D = TypeVar("D", bound="Document")


class NotAResultsFileError(ValueError):
    """A JSON file of none of the results kinds (no ``kind``, and a layout no earlier writer made)."""


def write_json(path: str | Path, data: Any) -> None:
    """``data`` as indented JSON at ``path``, atomically."""
    write_atomic(Path(path), json.dumps(data, indent=2, default=float) + "\n")


def _commands(one: Any, many: Sequence[Any]) -> list[str]:
    out = [str(c) for c in many if c]
    if one and str(one) not in out:
        out.insert(0, str(one))
    return out


@dataclass
class Document:
    """What every results file shares: its ``kind``, its ``format_version`` and ``extra``, the keys a
    writer recorded beyond the typed fields (a command, a git revision, options), kept as they are.

    Subclasses list their typed fields; on disk the fields and ``extra`` sit side by side at the top
    level, so a reader that knows only some of them still finds them where it looks.
    """

    KIND: ClassVar[str] = ""
    extra: dict[str, Any] = field(default_factory=dict, kw_only=True)

    def _fields(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "extra"}

    def to_dict(self) -> dict[str, Any]:
        """The file's JSON object: ``format_version``, ``kind``, ``extra``'s keys, then the fields."""
        clash = sorted(set(self.extra) & {*self._fields(), "format_version", "kind"})
        if clash:
            raise ValueError(f"{self.KIND} file: extra keys {clash} are fields of the schema")
        return {"format_version": FORMAT_VERSION, "kind": self.KIND, **self.extra, **self._fields()}

    @classmethod
    def from_dict(cls: type[D], data: Mapping[str, Any], where: str = "results file") -> D:
        """The document of ``data`` (a file's JSON object, legacy layouts upgraded first).

        Raises:
            ValueError: another kind, an unsupported version, or a missing field (the key is named).
        """
        data = upgrade(data, where)
        if data["kind"] != cls.KIND:
            raise ValueError(f"{where}: a {data['kind']!r} file, not {cls.KIND!r}")
        names = {f.name for f in dataclasses.fields(cls)} - {"extra"}
        required = {
            f.name
            for f in dataclasses.fields(cls)
            if f.default is dataclasses.MISSING
            and f.default_factory is dataclasses.MISSING
            and f.name != "extra"
        }
        missing = sorted(required - set(data))
        if missing:
            raise ValueError(f"{where}: {cls.KIND} file without {missing}")
        values = {k: data[k] for k in names if k in data}
        extra = {k: v for k, v in data.items() if k not in names and k not in ("format_version", "kind")}
        return cls(**cls._parse(values, where), extra=extra)

    @classmethod
    def _parse(cls, values: dict[str, Any], where: str) -> dict[str, Any]:
        """The fields' JSON values as the dataclass holds them (subclasses convert what they need)."""
        return values

    @classmethod
    def of(cls: type[D], values: Mapping[str, Any], where: str = "results") -> D:
        """The document of a writer's flat ``values``: the typed fields by name, the rest ``extra``."""
        return cls.from_dict({**values, "format_version": FORMAT_VERSION, "kind": cls.KIND}, where)

    def write(self, path: str | Path) -> None:
        """Write the file at ``path``, atomically."""
        write_json(path, self.to_dict())

    @classmethod
    def read(cls: type[D], path: str | Path) -> D:
        """The document in the file at ``path`` (``ValueError`` if it is not one of this kind)."""
        return cls.from_dict(json.loads(Path(path).read_text()), str(path))


@dataclass
class SettingsFile(Document):
    """Every episode of each evaluated setting (``python -m sb3_avt.evaluate``).

    Attributes:
        metadata: command, seed, tracker, env options and the like.
        results: by setting name.
    """

    KIND: ClassVar[str] = "settings"
    metadata: dict[str, Any] = field(default_factory=dict)
    results: dict[str, EvaluationResult] = field(default_factory=dict)

    def _fields(self) -> dict[str, Any]:
        return {"metadata": dict(self.metadata), "results": {k: r.to_dict() for k, r in self.results.items()}}

    @classmethod
    def _parse(cls, values: dict[str, Any], where: str) -> dict[str, Any]:
        results = {k: EvaluationResult.from_dict(r) for k, r in dict(values.get("results") or {}).items()}
        return {"metadata": dict(values.get("metadata") or {}), "results": results}


@dataclass
class TableFile(Document):
    """One summary row per setting of one tracker in one scene (``evaluate_tracker``'s
    ``<method>_<scene>.json``, ``evaluate_meta``'s ``meta_tracker.json``).

    Attributes:
        rows: setting name (``"Nav-0"``, ``"Meta-2"``) to a :func:`~sb3_avt.measure.metrics.summarise` dict.
        method: the method key of the rows (empty: read from the file's name and tracker).
        tracker: what was evaluated (a checkpoint file, a name).
        scene: the env's scene.
        episodes: episodes per setting.
        seed: episode ``i`` used env seed ``seed + i``.
        visibility: the "in view" rule.
        collision: which contacts were penalised.
        max_steps: the episode limit.
        commands: the commands that made the rows (``extra["command"]`` when one made them all).
        timing: wall-clock and CPU seconds per setting.
    """

    KIND: ClassVar[str] = "table"
    rows: dict[str, dict[str, Any]]
    method: str = ""
    tracker: str = ""
    scene: str = "simple_room"
    episodes: int | None = None
    seed: int | None = None
    visibility: str = "rays"
    collision: str = "contact"
    max_steps: int | None = None
    commands: list[str] = field(default_factory=list)
    timing: dict[str, dict[str, float]] = field(default_factory=dict)

    @classmethod
    def _parse(cls, values: dict[str, Any], where: str) -> dict[str, Any]:
        rows = values["rows"]
        if not isinstance(rows, Mapping) or not all(
            isinstance(s, Mapping) and "AR" in s for s in rows.values()
        ):
            raise ValueError(f"{where}: 'rows' is not a mapping of settings to summaries (AR, EL, SR, ...)")
        _check_method(values.get("method", ""), where)
        for setting, summary in rows.items():
            _check_summary(summary, f"{where}: rows[{setting!r}]")
        return {**values, "rows": {str(k): dict(s) for k, s in rows.items()}}

    @property
    def all_commands(self) -> list[str]:
        """``extra["command"]`` (if any) first, then :attr:`commands`, each once."""
        return _commands(self.extra.get("command"), self.commands)


#: Characters a method name may not hold: they would break or restyle the report's Markdown tables.
_TABLE_SYNTAX = re.compile(r"[`<>\x00-\x1f\x7f]")
#: Joins a method's key and its budget label (``evaluation.paper.BUDGET_SEP``); once at most.
_BUDGET_SEP = "|"


def _check_method(name: Any, where: str) -> None:
    """``ValueError`` for a method name that is not a string, or holds table syntax."""
    if not isinstance(name, str):
        raise ValueError(f"{where}: method {name!r} invalid; valid: a string")
    if _TABLE_SYNTAX.search(name) or name.count(_BUDGET_SEP) > 1:
        raise ValueError(
            f"{where}: method {name[:80]!r} invalid; valid: a name without backticks, '<', '>', control "
            f"characters or a second {_BUDGET_SEP!r} (one joins the method's key and its budget)"
        )


def _check_summary(summary: Mapping[str, Any], where: str) -> None:
    """``ValueError`` for a summary value that is not a finite number (or null), or a negative
    standard error (``*_se``)."""
    for key, value in summary.items():
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise ValueError(f"{where}[{key!r}] = {value!r} invalid; valid: a finite number")
        if str(key).endswith("_se") and value < 0:
            raise ValueError(f"{where}[{key!r}] = {value!r} invalid; valid: a standard error >= 0")


@dataclass
class CurriculumFile(Document):
    """The curriculum of a pool: one row per snapshot step and tracker (``evaluate_meta``'s
    ``curriculum.json``).

    Attributes:
        rows: each a summary with ``step`` and ``tracker``.
        episodes: episodes per row.
        commands: the commands whose rows it holds.
    """

    KIND: ClassVar[str] = "curriculum"
    rows: list[dict[str, Any]]
    episodes: int | None = None
    commands: list[str] = field(default_factory=list)

    @property
    def all_commands(self) -> list[str]:
        """``extra["command"]`` (if any) first, then :attr:`commands`, each once."""
        return _commands(self.extra.get("command"), self.commands)

    @classmethod
    def _parse(cls, values: dict[str, Any], where: str) -> dict[str, Any]:
        rows = values["rows"]
        if not isinstance(rows, list) or not all(
            isinstance(r, Mapping) and {"step", "tracker", "SR"} <= set(r) for r in rows
        ):
            raise ValueError(f"{where}: curriculum rows need step, tracker and SR")
        return {**values, "rows": [dict(r) for r in rows], "commands": list(values.get("commands") or [])}


@dataclass
class AdversarialFile(Document):
    """The adversarial test of one or more frozen trackers (``adversarial_test``'s ``adversarial.json``).

    Attributes:
        command: the command that made it.
        git_revision: the code's revision.
        zoo: the pool the adversaries started from.
        config: the resolved :class:`~sb3_avt.adversarial.trainer.AdversarialConfig` as a dict.
        trackers: by label: description, observation, every seed's curve, the summary and the table.
    """

    KIND: ClassVar[str] = "adversarial"
    command: str
    git_revision: str
    zoo: str
    config: dict[str, Any]
    trackers: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass
class GainsFile(Document):
    """The box controller's gains tuned per passive tracker (``baselines.tune``'s ``gains.json``).

    Attributes:
        trackers: by tracker name: ``gains``, ``params`` and how they were found.
    """

    KIND: ClassVar[str] = "gains"
    trackers: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass
class VideoIndex(Document):
    """The failure videos written for each setting (``--videos``'s ``index.json``).

    Attributes:
        settings: by setting name, one entry per video (``video``, ``top_down``, ``record``, ...).
    """

    KIND: ClassVar[str] = "videos"
    settings: dict[str, list[dict[str, Any]]] = field(default_factory=dict)

    @classmethod
    def _parse(cls, values: dict[str, Any], where: str) -> dict[str, Any]:
        settings = values.get("settings") or {}
        keys = {"video", "top_down", "record"}
        if not isinstance(settings, Mapping) or not all(
            isinstance(e, Mapping) and keys <= set(e) for entries in settings.values() for e in entries
        ):
            raise ValueError(f"{where}: every video entry needs the keys {sorted(keys)}")
        return {"settings": {str(k): [dict(e) for e in v] for k, v in settings.items()}}


DOCUMENTS: dict[str, type[Document]] = {
    cls.KIND: cls for cls in (SettingsFile, TableFile, CurriculumFile, AdversarialFile, GainsFile, VideoIndex)
}


def _legacy_kind(data: Mapping[str, Any], where: str) -> str:
    """The kind of a file written before ``kind`` was recorded, from its layout."""
    if "results" in data:
        return "settings"
    if isinstance(data.get("rows"), Mapping):
        return "table"
    if isinstance(data.get("rows"), list):
        return "curriculum"
    if "trackers" in data and "config" in data:
        return "adversarial"
    if data and all(isinstance(v, Mapping) and "gains" in v for v in data.values()):
        return "gains"
    if data and all(isinstance(v, list) for v in data.values()) and Path(where).name == "index.json":
        return "videos"
    raise NotAResultsFileError(f"{where}: not a results file (no 'kind'; valid kinds: {sorted(DOCUMENTS)})")


def upgrade(data: Any, where: str = "results file") -> dict[str, Any]:
    """``data`` with ``format_version`` and ``kind``: a current file as it is, a file of the layouts
    written before the schema had them (version 1 in all but the keys) upgraded in memory.

    Raises:
        ValueError: not a JSON object, an unknown kind or an unsupported version.
    """
    if not isinstance(data, Mapping):
        raise NotAResultsFileError(
            f"{where}: not a results file (a JSON {type(data).__name__}, not an object)"
        )
    data = dict(data)
    if "kind" not in data:
        kind = _legacy_kind({k: v for k, v in data.items() if k != "format_version"}, where)
        if kind == "gains":
            data = {"trackers": {k: v for k, v in data.items() if k != "format_version"}}
        elif kind == "videos":
            data = {"settings": {k: v for k, v in data.items() if k != "format_version"}}
        data = {"format_version": data.get("format_version", FORMAT_VERSION), "kind": kind, **data}
    version = data.get("format_version", FORMAT_VERSION)
    if version != FORMAT_VERSION:
        raise ValueError(
            f"{where}: results format_version {version!r} not supported; valid: {FORMAT_VERSION}"
        )
    if data["kind"] not in DOCUMENTS:
        raise ValueError(f"{where}: unknown results kind {data['kind']!r}; valid: {sorted(DOCUMENTS)}")
    data["format_version"] = version
    return data


def read_document(path: str | Path) -> Document:
    """The document in the results file at ``path``, of whichever kind it is.

    Raises:
        ValueError: not JSON, not a results file, or an unsupported version.
    """
    try:
        data = json.loads(Path(path).read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not JSON ({e})") from None
    data = upgrade(data, str(path))  # once: from_dict leaves a current file as it is
    return DOCUMENTS[data["kind"]].from_dict(data, str(path))


def save_results(results: Results, path: str | Path, metadata: Mapping[str, Any] | None = None) -> None:
    """Write evaluation results and ``metadata`` (command, seed, tracker, ...) as a
    :class:`SettingsFile`, atomically (each result as
    :meth:`~sb3_avt.measure.runner.EvaluationResult.to_dict` gives it)."""
    items = results.values() if isinstance(results, Mapping) else results
    SettingsFile(dict(metadata or {}), {r.setting: r for r in items}).write(path)  # type: ignore[union-attr]


def update_results(results: Results, path: str | Path, metadata: Mapping[str, Any]) -> None:
    """:func:`save_results`, keeping the settings the file at ``path`` holds and this run did not
    measure when it records the same evaluation (its metadata equal to ``metadata`` but for the
    command and git revision; another evaluation's file is replaced, as before). The file is read
    and rewritten under a lock (:func:`~sb3_avt.common.file_lock.locked`): of two runs into one
    file, neither loses the other's settings."""
    items = results.values() if isinstance(results, Mapping) else results
    mine = {r.setting: r for r in items}  # type: ignore[union-attr]
    Path(path).parent.mkdir(parents=True, exist_ok=True)  # the lock file lies beside it
    with locked(path):
        kept: dict[str, EvaluationResult] = {}
        if Path(path).is_file():
            try:
                old, old_metadata = load_results(path)
            except ValueError:  # not a results file of ours: replaced, as before
                old, old_metadata = {}, {}
            if _same_evaluation(old_metadata, metadata):
                kept = old
        save_results({**kept, **mine}, path, metadata)


def _same_evaluation(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    ignored = ("command", "git_revision")
    return {k: v for k, v in a.items() if k not in ignored} == {
        k: v for k, v in json.loads(json.dumps(b)).items() if k not in ignored
    }


def load_results(path: str | Path) -> tuple[dict[str, EvaluationResult], dict[str, Any]]:
    """Results keyed by setting, and the metadata, of a :class:`SettingsFile`."""
    document = SettingsFile.read(path)
    return document.results, document.metadata


__all__ = [
    "DOCUMENTS",
    "FORMAT_VERSION",
    "AdversarialFile",
    "CurriculumFile",
    "Document",
    "GainsFile",
    "NotAResultsFileError",
    "Results",
    "SettingsFile",
    "TableFile",
    "VideoIndex",
    "load_results",
    "read_document",
    "save_results",
    "update_results",
    "upgrade",
    "write_json",
]
