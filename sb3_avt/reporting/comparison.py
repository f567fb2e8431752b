"""Our measured results laid beside the paper's figures (:mod:`sb3_avt.evaluation.paper`).

A :class:`Measured` is one tracker's summary in one scene and setting, named by a method key of
:data:`~sb3_avt.evaluation.paper.METHODS`. :func:`comparison_markdown` lays a paper table's rows of
ours beside the paper's own, with our mislead / lost split and the normalised reward (AR over the
teacher's AR in the same setting, as the paper normalises its figure of reward against the number
of distractors, drawn by :func:`plot_normalised_reward`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sb3_avt.evaluation.paper import (  # noqa: E402
    BUDGET_SEP,
    METHODS,
    NOT_MEASURED,
    PAPER_TABLES,
    PAPER_TEACHER,
    SCENE_NAMES,
    SIMPLE_ROOM,
    Figures,
    PaperTable,
    method,
    paper_normalised_reward,
)
from sb3_avt.measure.runner import Setting  # noqa: E402
from sb3_avt.reporting.tables import markdown_table, value_se


@dataclass(frozen=True)
class Measured:
    """One tracker's measured summary in one scene and setting.

    Attributes:
        method: a method key (:data:`METHODS`).
        scene: the env's scene id.
        setting: the runner's setting name, e.g. ``"nav-4"``.
        summary: a :func:`~sb3_avt.measure.metrics.summarise` dict (AR, EL, SR, mislead, lost, Freq, ...).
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


def _paper_cells(figs: Figures | None) -> list[str]:
    if figs is None:
        return ["-", "-", "-"]
    return [f"{figs.AR:.0f}", f"{figs.EL:.0f}", f"{figs.SR:.2f}"]


def _our_cells(m: Measured | None, expected: bool) -> list[str]:
    if m is None:
        return [NOT_MEASURED if expected else "-", *["-"] * 6]
    s = m.summary
    return [
        value_se(s.get("AR"), "{:.0f}", s.get("AR_se")),
        value_se(s.get("EL"), "{:.0f}"),
        value_se(s.get("SR"), "{:.2f}", s.get("SR_se")),
        value_se(s.get("mislead"), "{:.2f}"),
        value_se(s.get("lost"), "{:.2f}"),
        value_se(s.get("Freq"), "{:.2f}"),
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
        key=lambda k: (order.index(base) if (base := k.partition(BUDGET_SEP)[0]) in order else len(order), k),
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
                value_se(paper_norm, "{:.2f}"),
                value_se(ours_norm, "{:.2f}"),
            ]
        )
    return rows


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
            markdown_table(COMPARISON_HEADER, comparison_rows(table, col.name, index)),
            "",
        ]
    return "\n".join(parts).rstrip() + "\n"


def paper_markdown(table: PaperTable) -> str:
    """The paper's table alone, as Markdown: one row per method, AR / EL / SR per column group."""
    header = ["method", *(f"{c.name} {k}" for c in table.columns for k in ("AR", "EL", "SR"))]
    rows = [[name, *(cell for f in figs for cell in _paper_cells(f))] for name, figs in table.rows.items()]
    return markdown_table(header, rows)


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


#: Our curves up to which the legend stays inside the panel; the panels' height and a legend line's
#: (inches); the columns of a legend below the panels.
LEGEND_INSIDE, PANEL_HEIGHT, LEGEND_LINE, LEGEND_COLUMNS = 8, 4.2, 0.18, 2
#: after each round of tab20's 20 colours the line style and marker change (the teacher keeps "--")
CURVE_DASHES, CURVE_MARKERS = ("-", ":", "-.", (0, (5, 1, 1, 1, 1, 1))), "osD^"


def curve_style(i: int) -> dict[str, Any]:
    """The ``i``-th curve's colour, line style and marker: no two of the first 80 curves look alike."""
    palette = plt.get_cmap("tab20").colors
    turn = i // len(palette) % len(CURVE_DASHES)
    return {"color": palette[i % len(palette)], "ls": CURVE_DASHES[turn], "marker": CURVE_MARKERS[turn]}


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
    # Beyond a handful of our curves the legend would cover the panel: it goes below both panels,
    # one entry a line, and the figure grows to hold it; curve_style keeps every curve apart.
    below = len(curves) > LEGEND_INSIDE
    height = PANEL_HEIGHT + (LEGEND_LINE * -(-len(curves) // LEGEND_COLUMNS) + 0.3 if below else 0.0)
    fig, axes = plt.subplots(
        1, 2 if include_paper else 1, figsize=(11 if include_paper else 6, height), sharey=True, squeeze=False
    )
    ax = axes[0, 0]
    for i, (key, points) in enumerate(curves.items()):
        style = (
            {"color": "black", "ls": "--"}
            if key == "teacher"
            else {**curve_style(i), "lw": 2.5 if key == "ours" else 1.5, "ms": 4}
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
        if a.get_legend_handles_labels()[0] and not (below and a is ax):
            a.legend(fontsize=7)
    ax.set_ylabel("normalised reward (AR / teacher AR)")
    if below:
        legend = height - PANEL_HEIGHT  # inches under the panels (their titles and x labels above it)
        fig.subplots_adjust(top=1 - 0.35 / height, bottom=(legend + 0.6) / height, left=0.07, right=0.98)
        handles, labels = ax.get_legend_handles_labels()
        fig.legend(
            handles,
            labels,
            fontsize=7,
            loc="upper left",
            bbox_to_anchor=(0.07, legend / height),
            frameon=False,
            ncol=LEGEND_COLUMNS,
        )
    else:
        fig.tight_layout()
    return fig


__all__ = [
    "COMPARISON_HEADER",
    "Measured",
    "comparison_markdown",
    "comparison_rows",
    "measured_index",
    "normalised_curves",
    "normalised_reward",
    "paper_markdown",
    "plot_normalised_reward",
    "table_methods",
    "teacher_ar",
    "unplaced",
]
