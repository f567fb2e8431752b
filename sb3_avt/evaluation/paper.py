"""The paper's own figures as data, and our measured results laid beside them.

The three tables of "Towards Distraction-Robust Active Visual Tracking" (ICML 2021), transcribed
from the paper's LaTeX source (``../shared/paper/distraction_robust_avt.tex``):

- :data:`SIMPLE_ROOM`: Simple Room, Nav-0..4 (scripted target and distractors), every method,
  the teacher (the meta tracker, grounded state) included (the appendix table ``3d-table``).
- :data:`ABLATION`: Nav-4 and Meta-2 (target and two distractors driven by the meta policies) for
  ours and the three ablations.
- :data:`TRANSFER`: the unseen scenes, Urban City (four distractors) and Parking Lot (two).

Each cell is AR / EL / SR (:class:`Figures`); the paper gives no mislead / lost split, so those
columns are ours only. A measured result (:class:`~sb3_avt.reporting.comparison.Measured`) is one tracker in one scene and
setting, named by a method key of :data:`METHODS` (``"teacher"``, ``"ours"``, ``"csrt"``, ...);
:func:`method_of` reads the key from a results file's metadata. Laying our results beside these
figures is :mod:`sb3_avt.reporting.comparison`'s work.

Example:
    >>> SIMPLE_ROOM.figures("Ours", "Nav-4")
    Figures(AR=250, EL=401, SR=0.54)
    >>> round(paper_normalised_reward("ATOM", "simple_room", "nav-4"), 2)
    0.25
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

#: Scene ids of the env (``sb3_avt.envs.scenes``) and the names the paper gives them.
SCENE_NAMES = {"simple_room": "Simple Room", "urban": "Urban City", "parking": "Parking Lot"}
_SCENE_ALIASES = {
    "simple_room": "simple_room",
    "simpleroom": "simple_room",
    "room": "simple_room",
    "urban": "urban",
    "urban_city": "urban",
    "urbancity": "urban",
    "parking": "parking",
    "parking_lot": "parking",
    "parkinglot": "parking",
}
NOT_MEASURED = "not measured"


@dataclass(frozen=True)
class Figures:
    """One cell of a paper table: AR (summed tracker reward), EL (episode length), SR (success rate)."""

    AR: float
    EL: float
    SR: float


@dataclass(frozen=True)
class Column:
    """A column group of a paper table: a setting in a scene.

    Attributes:
        name: the paper's heading, e.g. ``"Nav-4"`` or ``"Urban City"``.
        scene: the env's scene id (``"simple_room"``, ``"urban"``, ``"parking"``).
        setting: the runner's setting name, e.g. ``"nav-4"`` (see :class:`~sb3_avt.measure.runner.Setting`).
    """

    name: str
    scene: str
    setting: str

    @property
    def key(self) -> tuple[str, str]:
        """``(scene, setting)``: what a measured result must match."""
        return self.scene, self.setting


@dataclass(frozen=True)
class PaperTable:
    """A table of the paper: one :class:`Figures` per method and column.

    Attributes:
        key: short id (``"simple_room"``, ``"ablation"``, ``"transfer"``).
        title: what the table shows, in the paper's words.
        source: where it is in the paper.
        columns: the column groups, in the paper's order.
        rows: method name (as printed) -> figures, one per column.
        groups: which of our method groups (:data:`METHODS`) the table also lists.
    """

    key: str
    title: str
    source: str
    columns: tuple[Column, ...]
    rows: Mapping[str, tuple[Figures, ...]]
    groups: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        bad = [m for m, figs in self.rows.items() if len(figs) != len(self.columns)]
        assert not bad, f"{self.key}: rows {bad} do not have one cell per column"

    @property
    def methods(self) -> tuple[str, ...]:
        """The paper's method names, in the paper's order."""
        return tuple(self.rows)

    def column(self, name: str) -> Column:
        """The column of that heading (``"Nav-4"``) or setting (``"nav-4"``); ``KeyError`` otherwise."""
        for c in self.columns:
            if name in (c.name, c.setting):
                return c
        raise KeyError(f"{self.key} has no column {name!r}; valid: {[c.name for c in self.columns]}")

    def figures(self, method: str, column: str) -> Figures | None:
        """The paper's figures of ``method`` in ``column``, or ``None`` when the table lacks the method."""
        cells = self.rows.get(method)
        if cells is None:
            return None
        return cells[self.columns.index(self.column(column))]


def _row(*values: float) -> tuple[Figures, ...]:
    """Figures from a flat run of AR, EL, SR triples, as the LaTeX rows print them."""
    assert len(values) % 3 == 0
    return tuple(Figures(*values[k : k + 3]) for k in range(0, len(values), 3))


_NAV = tuple(Column(f"Nav-{k}", "simple_room", f"nav-{k}") for k in range(5))

SIMPLE_ROOM = PaperTable(
    key="simple_room",
    title="Simple Room with 0-4 scripted distractors (Nav-0..4)",
    source="appendix table 'Evaluating the active visual trackers on Simple Room' (label 3d-table)",
    columns=_NAV,
    rows={
        "DaSiamRPN": _row(170, 460, 0.80, 58, 343, 0.45, 45, 321, 0.37, 15, 302, 0.27, 3, 259, 0.23),
        "ATOM": _row(286, 497, 0.94, 210, 423, 0.77, 193, 403, 0.63, 117, 337, 0.40, 103, 318, 0.38),
        "DiMP": _row(336, 500, 1.00, 255, 449, 0.76, 204, 399, 0.59, 113, 339, 0.38, 97, 307, 0.26),
        "SARL": _row(368, 500, 1.00, 244, 422, 0.64, 163, 353, 0.46, 112, 325, 0.36, 87, 290, 0.23),
        "SARL+": _row(373, 500, 1.00, 226, 407, 0.60, 175, 370, 0.52, 126, 323, 0.38, 22, 263, 0.15),
        "AD-VAT": _row(356, 500, 1.00, 221, 401, 0.62, 171, 376, 0.50, 52, 276, 0.18, 16, 223, 0.16),
        "AD-VAT+": _row(373, 500, 1.00, 220, 418, 0.64, 128, 328, 0.35, 96, 304, 0.34, 35, 262, 0.18),
        "Ours": _row(412, 500, 1.00, 357, 471, 0.88, 303, 438, 0.76, 276, 427, 0.65, 250, 401, 0.54),
        "Teacher": _row(420, 500, 1.00, 413, 500, 1.00, 410, 500, 1.00, 409, 500, 1.00, 407, 500, 1.00),
    },
    groups=("teacher", "ours", "end-to-end", "two-stage", "reference", "other"),
)

ABLATION = PaperTable(
    key="ablation",
    title="Ablation of the visual policy learning, Simple Room (Nav-4 and Meta-2)",
    source="table 'Ablative analysis of the visual policy learning method in Simple Room'",
    columns=(_NAV[4], Column("Meta-2", "simple_room", "meta-2")),
    rows={
        "Ours": _row(250, 401, 0.54, 141, 396, 0.44),
        "w/o multi-agent curriculum": _row(232, 394, 0.53, -23, 283, 0.08),
        "w/o teacher-student learning": _row(76, 290, 0.22, 79, 340, 0.4),
        "w/o recurrent attention": _row(128, 193, 0.27, 75, 331, 0.32),
    },
    groups=("teacher", "ours", "ablation"),
)

TRANSFER = PaperTable(
    key="transfer",
    title="Transfer to unseen scenes: Urban City (4 distractors) and Parking Lot (2 distractors)",
    source="appendix table 'Comparison with baselines in unseen environment' (label transfer)",
    columns=(Column("Urban City", "urban", "nav-4"), Column("Parking Lot", "parking", "nav-2")),
    rows={
        "DaSiamRPN": _row(120, 301, 0.24, 52, 195, 0.10),
        "ATOM": _row(156, 336, 0.32, 113, 286, 0.25),
        "DiMP": _row(170, 348, 0.38, 111, 271, 0.24),
        "SARL": _row(97, 254, 0.20, 79, 266, 0.15),
        "SARL+": _row(74, 221, 0.16, 53, 237, 0.12),
        "AD-VAT": _row(32, 204, 0.06, 43, 232, 0.13),
        "AD-VAT+": _row(89, 245, 0.11, 35, 166, 0.08),
        "Ours": _row(227, 381, 0.51, 186, 331, 0.39),
    },
    groups=("teacher", "ours", "end-to-end", "two-stage", "reference", "other"),
)

PAPER_TABLES: dict[str, PaperTable] = {t.key: t for t in (SIMPLE_ROOM, ABLATION, TRANSFER)}
#: The paper's rows of the teacher (the meta tracker), which normalises the reward.
PAPER_TEACHER = "Teacher"


@dataclass(frozen=True)
class Method:
    """A tracker of this reproduction.

    Attributes:
        key: what results files are matched to (``"teacher"``, ``"ours"``, ``"csrt"``, ...).
        name: how the tables print it.
        group: ``"teacher"``, ``"ours"``, ``"ablation"``, ``"end-to-end"``, ``"two-stage"``, ``"reference"``
            or ``"other"``.
        paper: the paper's row it reproduces, or ``None`` when the paper has no counterpart.
        expected: the tables that should list it (as "not measured" until a result exists).
    """

    key: str
    name: str
    group: str
    paper: str | None = None
    expected: tuple[str, ...] = field(default=())


METHODS: dict[str, Method] = {
    m.key: m
    for m in (
        Method("teacher", "Teacher (meta tracker, grounded state)", "teacher", "Teacher", ("simple_room",)),
        Method("ours", "Ours (visual student, DAgger)", "ours", "Ours", tuple(PAPER_TABLES)),
        Method(
            "no_curriculum",
            "w/o multi-agent curriculum",
            "ablation",
            "w/o multi-agent curriculum",
            ("ablation",),
        ),
        Method(
            "no_teacher_student",
            "w/o teacher-student learning",
            "ablation",
            "w/o teacher-student learning",
            ("ablation",),
        ),
        Method(
            "no_attention", "w/o recurrent attention", "ablation", "w/o recurrent attention", ("ablation",)
        ),
        Method(
            "sarl", "SARL (visual RL, scripted target)", "end-to-end", "SARL", ("simple_room", "transfer")
        ),
        Method(
            "sarl+", "SARL+ (with 2 random distractors)", "end-to-end", "SARL+", ("simple_room", "transfer")
        ),
        Method("advat", "AD-VAT (vs a learning target)", "end-to-end", "AD-VAT", ("simple_room", "transfer")),
        Method(
            "advat+",
            "AD-VAT+ (with 2 random distractors)",
            "end-to-end",
            "AD-VAT+",
            ("simple_room", "transfer"),
        ),
        Method("csrt", "CSRT + box controller (two-stage)", "two-stage", None, ("simple_room", "transfer")),
        Method("kcf", "KCF + box controller (two-stage)", "two-stage", None, ("simple_room", "transfer")),
        Method("mil", "MIL + box controller (two-stage)", "two-stage", None, ("simple_room", "transfer")),
        Method(
            "nanotrack",
            "NanoTrack v2 (GOT-10k weights) + follow controller (two-stage; gains tuned on 120 Nav-0 episodes)",
            "two-stage",
            None,
            ("simple_room", "transfer"),
        ),
        Method(
            "oracle",
            "Oracle box (segmentation) + the same follow controller (privileged, ours only)",
            "reference",
            None,
            ("simple_room", "transfer"),
        ),
        Method(
            "follower", "Privileged follower (grounded state, ours only)", "reference", None, ("simple_room",)
        ),
        Method(
            "planner",
            "Privileged planner: the follower + A* around the map (grounded state and map, ours only)",
            "reference",
            None,
            ("simple_room", "transfer"),
        ),
        Method("random", "Random actions", "reference"),
    )
}
_ALIASES = {
    "meta tracker": "teacher",
    "meta_tracker": "teacher",
    "student": "ours",
    "w/o multi-agent curriculum": "no_curriculum",
    "w/o teacher-student learning": "no_teacher_student",
    "no_teacher": "no_teacher_student",
    "w/o recurrent attention": "no_attention",
    "privileged follower": "follower",
    "privileged planner": "planner",
}
_TOKEN_METHODS = {
    "teacher": "teacher",
    "student": "ours",
    "ours": "ours",
    "distill": "ours",
    "distilled": "ours",
    "csrt": "csrt",
    "kcf": "kcf",
    "mil": "mil",
    "nanotrack": "nanotrack",
    "sarl": "sarl",
    "sarl+": "sarl+",
    "advat": "advat",
    "advat+": "advat+",
    "follower": "follower",
    "planner": "planner",
    "random": "random",
}
_ZOO_TRACKER = re.compile(r"(^|/)tracker/tracker-\d+")


#: Joins a method's key and the budget it was trained at in a results key (:func:`budget_key`).
BUDGET_SEP = "|"


def budget_key(key: str, budget: str) -> str:
    """The results key of method ``key`` trained at a budget other than the paper's, e.g.
    ``budget_key("no_teacher_student", "cpu budget (77 min)")``: its rows are that method's, in
    the tables that list it, labelled with the budget, and never stand in for the paper's row.

    Raises:
        ValueError: an empty budget, or one holding :data:`BUDGET_SEP`.
    """
    budget = " ".join(str(budget).split())
    if not budget or BUDGET_SEP in budget:
        raise ValueError(f"budget {budget!r} invalid; valid: a non-empty label without {BUDGET_SEP!r}")
    return f"{method_of({'method': key})}{BUDGET_SEP}{budget}"


def method(key: str) -> Method:
    """The :class:`Method` of ``key``; an unknown key is a method of group ``"other"`` named by it.

    A :func:`budget_key` is its method's group and tables, named with the budget, with no paper row.
    """
    if key in METHODS:
        return METHODS[key]
    base, sep, budget = key.partition(BUDGET_SEP)
    if sep and base in METHODS:
        of = METHODS[base]
        return Method(key, f"{of.name}, {budget}", of.group, None, of.expected)
    return Method(key, key, "other")


def _tokens(text: str) -> list[str]:
    return [t for t in re.split(r"[^a-z0-9+]+", text.lower()) if t]


def method_of(metadata: Mapping[str, Any], name: str = "") -> str:
    """The method key of a results file, from its metadata, else from its file name.

    Looked at in turn: ``metadata["method"]`` (a key of :data:`METHODS`, or the paper's name of an
    ablation), ``metadata["tracker"]`` (a pool entry such as ``zoo/meta/tracker/tracker-...zip`` is
    the meta tracker; a word ``student``, ``csrt``, ``kcf``, ``mil``, ``follower``, ``random``
    names the others), then the words of ``name`` (the file's path inside ``results/``).

    Args:
        metadata: the ``metadata`` of a results file (see :func:`~sb3_avt.measure.results.save_results`).
        name: the file's path, e.g. ``"baselines/csrt_nav.json"``.

    Returns:
        A key of :data:`METHODS`, or the tracker description itself when nothing matches.
    """
    explicit = str(metadata.get("method") or "").strip()
    if explicit:
        base, sep, budget = explicit.partition(BUDGET_SEP)
        base = _ALIASES.get(base.strip().lower(), base.strip())
        return f"{base}{sep}{budget.strip()}" if sep else base
    tracker = str(metadata.get("tracker") or "").strip()
    if tracker.lower() in _ALIASES:
        return _ALIASES[tracker.lower()]
    if _ZOO_TRACKER.search(tracker):
        return "teacher"
    for text in (tracker, name):
        for token in _tokens(text):
            if token in _TOKEN_METHODS:
                return _TOKEN_METHODS[token]
    return tracker or name or "unknown"


def scene_of(value: Any) -> str:
    """The env's scene id of a scene name or alias (``"Urban City"`` -> ``"urban"``); ``ValueError`` otherwise."""
    key = re.sub(r"[\s-]+", "_", str(value).strip().lower())
    if key not in _SCENE_ALIASES:
        raise ValueError(f"unknown scene {value!r}; valid: {sorted(SCENE_NAMES)}")
    return _SCENE_ALIASES[key]


def paper_figures(method_name: str, scene: str, setting: str) -> Figures | None:
    """The paper's figures of a method (its printed name) in a scene and setting, from any of its tables."""
    for table in PAPER_TABLES.values():
        for column in table.columns:
            if column.key == (scene, setting) and method_name in table.rows:
                return table.figures(method_name, column.name)
    return None


def paper_normalised_reward(method_name: str, scene: str, setting: str) -> float | None:
    """The paper's AR of a method divided by the paper's teacher AR in that setting (``None`` without a teacher)."""
    figs = paper_figures(method_name, scene, setting)
    teacher = paper_figures(PAPER_TEACHER, scene, setting)
    if figs is None or teacher is None:
        return None
    return figs.AR / teacher.AR


__all__ = [
    "ABLATION",
    "METHODS",
    "NOT_MEASURED",
    "PAPER_TABLES",
    "PAPER_TEACHER",
    "SCENE_NAMES",
    "SIMPLE_ROOM",
    "TRANSFER",
    "Column",
    "Figures",
    "Method",
    "PaperTable",
    "method",
    "method_of",
    "paper_figures",
    "paper_normalised_reward",
    "scene_of",
]
