"""The paper's own figures as data, and our measured results laid beside them.

The three tables of "Towards Distraction-Robust Active Visual Tracking" (ICML 2021), transcribed
from the paper's LaTeX source (``../shared/paper/distraction_robust_avt.tex``):

- :data:`SIMPLE_ROOM`: Simple Room, Nav-0..4 (scripted target and distractors), every method,
  the teacher (the meta tracker, grounded state) included (the appendix table ``3d-table``).
- :data:`ABLATION`: Nav-4 and Meta-2 (target and two distractors driven by the meta policies) for
  ours and the three ablations.
- :data:`TRANSFER`: the unseen scenes, Urban City (four distractors) and Parking Lot (two).

Each cell is AR / EL / SR (:class:`Figures`); the paper gives no mislead / lost split, so those
columns are ours only. A measured result (:class:`Measured`) is one tracker in one scene and
setting, named by a method key of :data:`METHODS` (``"teacher"``, ``"ours"``, ``"csrt"``, ...);
:func:`method_of` reads the key from a results file's metadata. :func:`comparison_markdown` lays a
table of ours beside the paper's, and the normalised reward is AR divided by the teacher's AR in
the same setting, as the paper normalises its figure of reward against distractors
(:func:`plot_normalised_reward`).

Example:
    >>> SIMPLE_ROOM.figures("Ours", "Nav-4")
    Figures(AR=250, EL=401, SR=0.54)
    >>> round(paper_normalised_reward("ATOM", "simple_room", "nav-4"), 2)
    0.25
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sb3_avt.evaluation.runner import Setting  # noqa: E402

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
        setting: the runner's setting name, e.g. ``"nav-4"`` (see :class:`~sb3_avt.evaluation.runner.Setting`).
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
    groups=("teacher", "ours", "two-stage", "reference", "other"),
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
    groups=("teacher", "ours", "two-stage", "reference", "other"),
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
            "follower", "Privileged follower (grounded state, ours only)", "reference", None, ("simple_room",)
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
    "sarl": "sarl",
    "sarl+": "sarl+",
    "advat": "advat",
    "advat+": "advat+",
    "follower": "follower",
    "random": "random",
}
_ZOO_TRACKER = re.compile(r"(^|/)tracker/tracker-\d+")


def method(key: str) -> Method:
    """The :class:`Method` of ``key``; an unknown key is a method of group ``"other"`` named by it."""
    return METHODS.get(key) or Method(key, key, "other")


def _tokens(text: str) -> list[str]:
    return [t for t in re.split(r"[^a-z0-9+]+", text.lower()) if t]


def method_of(metadata: Mapping[str, Any], name: str = "") -> str:
    """The method key of a results file, from its metadata, else from its file name.

    Looked at in turn: ``metadata["method"]`` (a key of :data:`METHODS`, or the paper's name of an
    ablation), ``metadata["tracker"]`` (a pool entry such as ``zoo/meta/tracker/tracker-...zip`` is
    the meta tracker; a word ``student``, ``csrt``, ``kcf``, ``mil``, ``follower``, ``random``
    names the others), then the words of ``name`` (the file's path inside ``results/``).

    Args:
        metadata: the ``metadata`` of a results file (see :func:`~sb3_avt.evaluation.report.save_results`).
        name: the file's path, e.g. ``"baselines/csrt_nav.json"``.

    Returns:
        A key of :data:`METHODS`, or the tracker description itself when nothing matches.
    """
    explicit = str(metadata.get("method") or "").strip()
    if explicit:
        return _ALIASES.get(explicit.lower(), explicit)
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


@dataclass(frozen=True)
class Measured:
    """One tracker's measured summary in one scene and setting.

    Attributes:
        method: a method key (:data:`METHODS`).
        scene: the env's scene id.
        setting: the runner's setting name, e.g. ``"nav-4"``.
        summary: a :func:`~sb3_avt.evaluation.metrics.summarise` dict (AR, EL, SR, mislead, lost, Freq, ...).
        source: the results file it came from.
        tracker: the file's description of the tracker (a checkpoint, ``"privileged follower"``, ...).
    """

    method: str
    scene: str
    setting: str
    summary: Mapping[str, Any]
    source: str = ""
    tracker: str = ""

    @property
    def key(self) -> tuple[str, str, str]:
        """``(method, scene, setting)``."""
        return self.method, self.scene, self.setting


def measured_index(measured: Iterable[Measured]) -> dict[tuple[str, str, str], Measured]:
    """By ``(method, scene, setting)``; of two results of the same key the one of more episodes wins."""
    out: dict[tuple[str, str, str], Measured] = {}
    for m in measured:
        old = out.get(m.key)
        if old is None or m.summary.get("episodes", 0) >= old.summary.get("episodes", 0):
            out[m.key] = m
    return out


def teacher_ar(measured: Mapping[tuple[str, str, str], Measured], scene: str, setting: str) -> float | None:
    """Our teacher's (the meta tracker's) AR in that scene and setting, if measured."""
    m = measured.get(("teacher", scene, setting))
    return None if m is None else m.summary.get("AR")


def normalised_reward(
    measured: Mapping[tuple[str, str, str], Measured], method_key: str, scene: str, setting: str
) -> float | None:
    """Our AR of ``method_key`` divided by our teacher's AR in the same scene and setting (``None`` if either is missing)."""
    m = measured.get((method_key, scene, setting))
    teacher = teacher_ar(measured, scene, setting)
    if m is None or not teacher or m.summary.get("AR") is None:
        return None
    return m.summary["AR"] / teacher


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


def _fmt(value: float | None, fmt: str, se: float | None = None) -> str:
    if value is None:
        return "-"
    text = fmt.format(value)
    if se:
        text += " ± " + fmt.format(se)
    return text


def _paper_cells(figs: Figures | None) -> list[str]:
    if figs is None:
        return ["-", "-", "-"]
    return [f"{figs.AR:.0f}", f"{figs.EL:.0f}", f"{figs.SR:.2f}"]


def _our_cells(m: Measured | None, expected: bool) -> list[str]:
    if m is None:
        return [NOT_MEASURED if expected else "-", *["-"] * 6]
    s = m.summary
    return [
        _fmt(s.get("AR"), "{:.0f}", s.get("AR_se")),
        _fmt(s.get("EL"), "{:.0f}"),
        _fmt(s.get("SR"), "{:.2f}", s.get("SR_se")),
        _fmt(s.get("mislead"), "{:.2f}"),
        _fmt(s.get("lost"), "{:.2f}"),
        _fmt(s.get("Freq"), "{:.2f}"),
        str(s.get("episodes", "-")),
    ]


def table_methods(
    table: PaperTable, measured: Mapping[tuple[str, str, str], Measured]
) -> list[tuple[str | None, str | None]]:
    """The rows of ``table`` beside ours: ``(paper method name, our method key)`` pairs, either may be ``None``.

    The paper's rows come first, in its order, each paired with the method of ours that reproduces it;
    then our methods the paper lacks (two-stage OpenCV baselines, the privileged follower, ...) that
    the table expects (:attr:`Method.expected`) or that have a result in one of its columns.
    """
    keys = {c.key for c in table.columns}
    ours = {key for (key, scene, setting) in measured if (scene, setting) in keys}
    ours |= {k for k, m in METHODS.items() if table.key in m.expected}
    by_paper = {method(k).paper: k for k in ours if method(k).paper}
    rows: list[tuple[str | None, str | None]] = [(p, by_paper.get(p)) for p in table.methods]
    order = list(METHODS)
    extra = sorted(
        (k for k in ours if method(k).paper not in table.rows and method(k).group in table.groups),
        key=lambda k: (order.index(k) if k in order else len(order), k),
    )
    # the teacher has no row in the ablation and transfer tables, but normalises the reward there
    rows += [(None, k) for k in extra]
    return rows


def unplaced(measured: Iterable[Measured] | Mapping[tuple[str, str, str], Measured]) -> list[Measured]:
    """Our results that no paper table shows (e.g. a Meta-2 result of the follower, or Nav-1 in Urban City)."""
    index = measured if isinstance(measured, Mapping) else measured_index(measured)
    placed = {
        (key, *col.key)
        for table in PAPER_TABLES.values()
        for _, key in table_methods(table, index)
        if key
        for col in table.columns
    }
    return [m for k, m in index.items() if k not in placed]


COMPARISON_HEADER = (
    "method",
    "paper AR",
    "paper EL",
    "paper SR",
    "AR",
    "EL",
    "SR",
    "mislead",
    "lost",
    "Freq",
    "episodes",
    "norm. reward (paper)",
    "norm. reward",
)


def comparison_rows(
    table: PaperTable, column: str, measured: Mapping[tuple[str, str, str], Measured]
) -> list[list[str]]:
    """String cells of one column group of ``table``: the paper's figures, ours, both normalised rewards.

    Args:
        table: a paper table (:data:`PAPER_TABLES`).
        column: its heading (``"Nav-4"``) or setting (``"nav-4"``).
        measured: our results, as :func:`measured_index` keys them.

    Returns:
        One list of cells per row, in the order of :data:`COMPARISON_HEADER`.
    """
    col = table.column(column)
    rows = []
    for paper_name, key in table_methods(table, measured):
        figs = table.figures(paper_name, col.name) if paper_name else None
        m = measured.get((key, *col.key)) if key else None
        expected = key is not None and table.key in method(key).expected
        name = method(key).name if key else f"{paper_name} (paper only)"
        ours_norm = normalised_reward(measured, key, *col.key) if key else None
        paper_norm = paper_normalised_reward(paper_name, *col.key) if paper_name else None
        rows.append(
            [
                name,
                *_paper_cells(figs),
                *_our_cells(m, expected or (key is not None and figs is not None)),
                _fmt(paper_norm, "{:.2f}"),
                _fmt(ours_norm, "{:.2f}"),
            ]
        )
    return rows


def _markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def comparison_markdown(
    table: PaperTable, measured: Iterable[Measured] | Mapping[tuple[str, str, str], Measured], level: int = 3
) -> str:
    """Markdown of ``table`` beside our results: one sub-table per column group (setting).

    The paper's AR / EL / SR sit beside ours (with standard errors), our mislead / lost split and
    Freq (distractors in view per step), and the normalised reward (AR over the teacher's AR in the
    same setting) of both. Methods of ours the table expects but that have no result yet read
    "not measured"; the paper's rows we do not reproduce read "(paper only)".

    Args:
        table: a paper table (:data:`PAPER_TABLES`).
        measured: our results (a sequence, or :func:`measured_index` of one).
        level: Markdown heading level of the sub-tables.
    """
    index = measured if isinstance(measured, Mapping) else measured_index(measured)
    parts = []
    for col in table.columns:
        scene = SCENE_NAMES.get(col.scene, col.scene)
        where = "" if scene == col.name else f"{scene}, "
        heading = f"{col.name} ({where}setting `{col.setting}`)"
        parts += [
            "#" * level + " " + heading,
            "",
            _markdown(COMPARISON_HEADER, comparison_rows(table, col.name, index)),
            "",
        ]
    return "\n".join(parts).rstrip() + "\n"


def paper_markdown(table: PaperTable) -> str:
    """The paper's table alone, as Markdown: one row per method, AR / EL / SR per column group."""
    header = ["method", *(f"{c.name} {k}" for c in table.columns for k in ("AR", "EL", "SR"))]
    rows = [[name, *(cell for f in figs for cell in _paper_cells(f))] for name, figs in table.rows.items()]
    return _markdown(header, rows)


def nav_counts(scene: str = "simple_room") -> list[int]:
    """The distractor counts of the paper's Nav-x columns (0..4)."""
    return [Setting.parse(c.setting).num_distractors for c in SIMPLE_ROOM.columns if c.scene == scene]


def normalised_curves(
    measured: Iterable[Measured] | Mapping[tuple[str, str, str], Measured], scene: str = "simple_room"
) -> dict[str, list[tuple[int, float]]]:
    """Our normalised reward against the number of distractors (Nav-x), per method with any point."""
    index = measured if isinstance(measured, Mapping) else measured_index(measured)
    curves: dict[str, list[tuple[int, float]]] = {}
    for key in dict.fromkeys(k for k, s, _ in index if s == scene):
        points = []
        for n in nav_counts():
            value = normalised_reward(index, key, scene, f"nav-{n}")
            if value is not None:
                points.append((n, value))
        if points:
            curves[key] = points
    return curves


def plot_normalised_reward(
    measured: Iterable[Measured] | Mapping[tuple[str, str, str], Measured], include_paper: bool = True
) -> plt.Figure:
    """Normalised reward against the number of scripted distractors in Simple Room (the paper's figure).

    Left: every tracker of ours with a result and a teacher result in the same setting (the teacher
    itself is the line at 1). Right (``include_paper``): the paper's methods, normalised by the
    paper's teacher row.

    Args:
        measured: our results.
        include_paper: add the paper's panel.
    """
    curves = normalised_curves(measured)
    fig, axes = plt.subplots(
        1, 2 if include_paper else 1, figsize=(11 if include_paper else 6, 4.2), sharey=True, squeeze=False
    )
    ax = axes[0, 0]
    for key, points in curves.items():
        style = (
            {"color": "black", "ls": "--"}
            if key == "teacher"
            else {"marker": "o", "lw": 2.5 if key == "ours" else 1.5}
        )
        ax.plot(*zip(*points, strict=True), label=method(key).name, **style)
    if not curves:
        ax.text(
            0.5,
            0.5,
            "no results with a teacher result\nin the same setting",
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
    ax.set_title("this reproduction")
    panels = [ax]
    if include_paper:
        pax = axes[0, 1]
        for name in SIMPLE_ROOM.methods:
            points = [(n, paper_normalised_reward(name, "simple_room", f"nav-{n}")) for n in nav_counts()]
            style = (
                {"color": "black", "ls": "--"}
                if name == PAPER_TEACHER
                else {"marker": "s", "ms": 4, "lw": 2.5 if name == "Ours" else 1.2}
            )
            pax.plot(*zip(*points, strict=True), label=name, **style)
        pax.set_title("the paper (AR over its teacher's AR)")
        panels.append(pax)
    for a in panels:
        a.set_xlabel("number of distractors (Nav-x, Simple Room)")
        a.set_xticks(nav_counts())
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7)
    ax.set_ylabel("normalised reward (AR / teacher AR)")
    fig.tight_layout()
    return fig


__all__ = [
    "ABLATION",
    "COMPARISON_HEADER",
    "METHODS",
    "NOT_MEASURED",
    "PAPER_TABLES",
    "PAPER_TEACHER",
    "SCENE_NAMES",
    "SIMPLE_ROOM",
    "TRANSFER",
    "Column",
    "Figures",
    "Measured",
    "Method",
    "PaperTable",
    "comparison_markdown",
    "comparison_rows",
    "measured_index",
    "method",
    "method_of",
    "normalised_curves",
    "normalised_reward",
    "paper_figures",
    "paper_markdown",
    "paper_normalised_reward",
    "plot_normalised_reward",
    "scene_of",
    "table_methods",
    "teacher_ar",
    "unplaced",
]
