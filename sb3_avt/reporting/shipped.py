"""Which results are the shipped methods': ``results/shipped.yaml``, typed and validated.

A results folder holds the rows of every method ever measured (earlier recipes, continuations,
other rules); the method keys alone do not say which are shipped (the shipped ablations and a later
study's ``no_attention`` share a key's base). ``shipped.yaml`` names them, one entry per shipped
method: its role, the results files that hold its rows and the budget it was trained at::

    format_version: 1
    methods:
      - role: student            # student, teacher, ablation, baseline or reference
        files: [student/ours_cpu_preset_*.json]   # glob patterns under the results folder
        budget: "cpu preset: 52K of the paper's 2M DAgger steps"
        readme: student/README.md                 # optional: where its detail is

Adding a shipped baseline is one more entry. The report's first section shows these rows only,
each with its budget; every other row goes to its history section.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from sb3_avt.evaluation.paper import BUDGET_SEP, method
from sb3_avt.reporting.comparison import Measured

SHIPPED = "shipped.yaml"
FORMAT_VERSION = 1
#: The roles, in the order the report lists them.
ROLES = ("student", "teacher", "ablation", "baseline", "reference")
_FIELDS = {"role", "files", "budget", "readme", "name"}


class ShippedListWarning(UserWarning):
    """A shipped method whose files hold no rows yet (its rows read "not measured")."""


@dataclass(frozen=True)
class ShippedMethod:
    """One shipped method.

    Attributes:
        role: one of :data:`ROLES`.
        files: glob patterns of its results files, relative to the results folder.
        budget: what it was trained at (always shown beside its rows).
        readme: its study folder's README, relative to the results folder (optional).
        name: how the tables name it (default: its method's name, without the budget).
    """

    role: str
    files: tuple[str, ...]
    budget: str
    readme: str | None = None
    name: str | None = None

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise ValueError(f"shipped method role {self.role!r} invalid; valid: {list(ROLES)}")
        if not self.files or not all(isinstance(f, str) and f.strip() for f in self.files):
            raise ValueError(f"shipped {self.role}: 'files' must be a non-empty list of glob patterns")
        if not isinstance(self.budget, str) or not self.budget.strip():
            raise ValueError(f"shipped {self.role} {list(self.files)}: 'budget' must be a non-empty label")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ShippedMethod:
        """An entry of ``shipped.yaml``; ``ValueError`` for unknown or missing fields."""
        if not isinstance(data, Mapping):
            raise ValueError(f"a shipped method is a mapping of {sorted(_FIELDS)}, not {data!r}")
        unknown = set(data) - _FIELDS
        if unknown:
            raise ValueError(f"shipped method fields {sorted(unknown)} unknown; valid: {sorted(_FIELDS)}")
        missing = {"role", "files", "budget"} - set(data)
        if missing:
            raise ValueError(f"shipped method {dict(data)} lacks {sorted(missing)}")
        files = data["files"]
        files = (files,) if isinstance(files, str) else tuple(files)
        return cls(str(data["role"]), files, data["budget"], data.get("readme"), data.get("name"))

    def matches(self, source: str) -> bool:
        """Whether a results file (relative path) is one of this method's."""
        return any(
            Path(source).match(p) and len(Path(source).parts) == len(Path(p).parts) for p in self.files
        )


@dataclass(frozen=True)
class ShippedRow:
    """A shipped method with the rows read from its files.

    Attributes:
        entry: its entry in ``shipped.yaml``.
        key: the method key its files' rows carry (``None``: no rows yet).
        measured: its rows, by ``(scene, setting)``.
    """

    entry: ShippedMethod
    key: str | None
    measured: Mapping[tuple[str, str], Measured]

    @property
    def role(self) -> str:
        """The entry's role."""
        return self.entry.role

    @property
    def name(self) -> str:
        """The entry's name, else its method's name without the budget."""
        if self.entry.name:
            return self.entry.name
        if self.key is None:
            return ", ".join(self.entry.files)
        return method(self.key.partition(BUDGET_SEP)[0]).name

    @property
    def label(self) -> str:
        """Its name and budget, as the figure's legend shows it."""
        return f"{self.name} [{self.entry.budget}]"


def load_shipped(root: str | Path) -> list[ShippedMethod] | None:
    """The entries of ``<root>/shipped.yaml``, or ``None`` when the folder has none.

    Raises:
        ValueError: the file is not a valid shipped list (wrong version, fields, roles).
    """
    path = Path(root) / SHIPPED
    if not path.is_file():
        return None
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, Mapping) or data.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{path}: not a shipped list of format_version {FORMAT_VERSION}")
    entries = data.get("methods")
    if not isinstance(entries, list) or not entries:
        raise ValueError(f"{path}: 'methods' must be a non-empty list")
    try:
        return [ShippedMethod.from_dict(e) for e in entries]
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


def shipped_rows(entries: Sequence[ShippedMethod], measured: Iterable[Measured]) -> list[ShippedRow]:
    """Each entry with its rows, in :data:`ROLES` order then the file's order.

    Warns:
        ShippedListWarning: an entry's files hold no rows (it stays, with no rows).

    Raises:
        ValueError: an entry's files carry rows of more than one method, or a file is two entries'.
    """
    measured = list(measured)
    rows, owner = [], {}
    for entry in sorted(entries, key=lambda e: ROLES.index(e.role)):
        mine = [m for m in measured if entry.matches(m.source)]
        keys = sorted({m.method for m in mine})
        if len(keys) > 1:
            raise ValueError(f"shipped {entry.role} {list(entry.files)}: files of several methods {keys}")
        for m in mine:
            if owner.setdefault(m.source, entry) is not entry:
                raise ValueError(f"results file {m.source} is named by two shipped methods")
        if not mine:
            warnings.warn(
                f"shipped {entry.role} {list(entry.files)}: no results rows yet (not measured)",
                ShippedListWarning,
                stacklevel=2,
            )
        rows.append(ShippedRow(entry, keys[0] if keys else None, {(m.scene, m.setting): m for m in mine}))
    return rows


def is_shipped(rows: Sequence[ShippedRow], m: Measured) -> bool:
    """Whether a measured row is one of the shipped methods'."""
    return any(r.entry.matches(m.source) for r in rows)


__all__ = [
    "FORMAT_VERSION",
    "ROLES",
    "SHIPPED",
    "ShippedListWarning",
    "ShippedMethod",
    "ShippedRow",
    "is_shipped",
    "load_shipped",
    "shipped_rows",
]
