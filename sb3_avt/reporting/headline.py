"""The report's first section: the shipped methods beside the paper, and SR by setting as a figure.

:func:`answer_markdown` is the first screen (the paper's student and teacher beside the shipped
ones, and the best baseline of each, SR per setting); :func:`paper_table_markdown` lays one paper
table's rows beside the shipped methods' only (:mod:`sb3_avt.reporting.shipped`), each with its
budget; :func:`plot_sr_by_setting` draws SR by setting for the shipped student, teacher and best
shipped baseline, with the paper's student as a marker. The best baseline is computed per setting
from the shipped baselines present, so a new one counts as soon as its entry and files exist.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sb3_avt.evaluation.paper import (  # noqa: E402
    BUDGET_SEP,
    PAPER_TABLES,
    PAPER_TEACHER,
    Column,
    PaperTable,
    method,
    paper_figures,
)
from sb3_avt.reporting.comparison import Measured, paper_markdown  # noqa: E402
from sb3_avt.reporting.shipped import SHIPPED, ShippedRow  # noqa: E402
from sb3_avt.reporting.tables import markdown_table, summary_markdown, value_se  # noqa: E402

SR_PLOT = "sr_by_setting.png"
PAPER_STUDENT = "Ours"
#: The paper's budget for its student, as its text gives it.
PAPER_STUDENT_BUDGET = "2M DAgger steps"
PAPER_BUDGET = "the paper's"


def columns() -> list[Column]:
    """Every column of the paper's tables, once each, in the tables' order."""
    return list({c.key: c for t in PAPER_TABLES.values() for c in t.columns}.values())


def _role(rows: Sequence[ShippedRow], role: str) -> ShippedRow | None:
    return next((r for r in rows if r.role == role), None)


def best_baseline(rows: Sequence[ShippedRow], column: Column) -> tuple[ShippedRow, Measured] | None:
    """The shipped baseline of highest SR in that column (``None`` when none has a row there)."""
    present = [(r, r.measured[column.key]) for r in rows if r.role == "baseline" and column.key in r.measured]
    return max(present, key=lambda p: p[1].summary.get("SR") or 0.0, default=None)


def _sr(m: Measured | None) -> str:
    return "-" if m is None else value_se(m.summary.get("SR"), "{:.2f}", m.summary.get("SR_se"))


def _paper_sr(name: str, column: Column) -> str:
    figs = paper_figures(name, *column.key)
    return "-" if figs is None else f"{figs.SR:.2f}"


def _paper_best(column: Column) -> str:
    found = [
        (t.figures(name, column.name), name)
        for t in PAPER_TABLES.values()
        if column in t.columns
        for name in t.methods
        if name not in (PAPER_STUDENT, PAPER_TEACHER) and not name.startswith("w/o")
    ]
    if not found:
        return "-"
    figs, name = max(found, key=lambda p: p[0].SR)
    return f"{figs.SR:.2f} {name}"


def answer_markdown(rows: Sequence[ShippedRow]) -> str:
    """SR per setting: the paper's student and teacher, the shipped ones, the best baseline of each."""
    cols = columns()
    student, teacher = _role(rows, "student"), _role(rows, "teacher")

    def shipped(r: ShippedRow | None, what: str) -> list[str]:
        if r is None:
            return [f"shipped {what}: none in shipped.yaml", *["-"] * len(cols)]
        return [f"**shipped {what}** ({r.entry.budget})", *(_sr(r.measured.get(c.key)) for c in cols)]

    def best(c: Column) -> str:
        found = best_baseline(rows, c)
        return "-" if found is None else f"{_sr(found[1])} {found[0].name.split(' (')[0]}"

    body = [
        [f"the paper's student, Ours ({PAPER_STUDENT_BUDGET})", *(_paper_sr(PAPER_STUDENT, c) for c in cols)],
        shipped(student, "student"),
        [f"the paper's teacher ({PAPER_BUDGET} budget)", *(_paper_sr(PAPER_TEACHER, c) for c in cols)],
        shipped(teacher, "teacher (meta tracker)"),
        ["the paper's best baseline", *(_paper_best(c) for c in cols)],
        ["best shipped baseline (budgets below)", *(best(c) for c in cols)],
    ]
    return markdown_table(["SR", *(c.name for c in cols)], body)


def _cell(summary: Mapping[str, Any] | None) -> str:
    if summary is None:
        return "-"
    ar = value_se(summary.get("AR"), "{:.0f}", summary.get("AR_se"))
    sr = value_se(summary.get("SR"), "{:.2f}", summary.get("SR_se"))
    return f"{ar} / {value_se(summary.get('EL'), '{:.0f}')} / {sr}"


def table_rows(table: PaperTable, rows: Sequence[ShippedRow]) -> list[ShippedRow]:
    """The shipped methods a paper table lists: those of its method groups with a row in one of its columns."""
    keys = {c.key for c in table.columns}
    return [
        r
        for r in rows
        if keys & set(r.measured) and r.key and method(r.key.partition(BUDGET_SEP)[0]).group in table.groups
    ]


def paper_table_markdown(table: PaperTable, rows: Sequence[ShippedRow]) -> str:
    """The paper's rows, then the shipped methods' (AR / EL / SR per column), each with its budget."""
    header = ["method", "budget", *(c.name for c in table.columns)]
    body = [[name, PAPER_BUDGET, *(_cell(asdict(f)) for f in figs)] for name, figs in table.rows.items()]
    body += [
        [
            f"**{r.name}** (shipped {r.role})",
            r.entry.budget,
            *(_cell(m.summary if (m := r.measured.get(c.key)) else None) for c in table.columns),
        ]
        for r in table_rows(table, rows)
    ]
    return markdown_table(header, body)


def failures_markdown(rows: Sequence[ShippedRow]) -> str:
    """Per shipped method and setting: mislead / lost / Freq and the reward normalised by the shipped teacher."""
    cols = [c for c in columns() if any(c.key in r.measured for r in rows)]
    teacher = _role(rows, "teacher")

    def cell(r: ShippedRow, c: Column) -> str:
        m = r.measured.get(c.key)
        if m is None:
            return "-"
        s = m.summary
        t = teacher.measured.get(c.key) if teacher else None
        norm = s.get("AR") / t.summary["AR"] if t is not None and t.summary.get("AR") else None
        parts = (value_se(s.get(k), "{:.2f}") for k in ("mislead", "lost", "Freq"))
        return f"{' / '.join(parts)} / {value_se(norm, '{:.2f}')}"

    body = [[f"{r.name} ({r.role})", *(cell(r, c) for c in cols)] for r in rows if r.measured]
    return markdown_table(["mislead / lost / Freq / norm. reward", *(c.name for c in cols)], body)


def shipped_list_markdown(rows: Sequence[ShippedRow]) -> str:
    """The shipped methods: role, name, budget, files, episodes, report."""
    body = []
    for r in rows:
        episodes = sorted({str(m.summary.get("episodes", "-")) for m in r.measured.values()})
        readme = f"[{r.entry.readme}]({r.entry.readme})" if r.entry.readme else "-"
        files = ", ".join(f"`{f}`" for f in r.entry.files)
        body.append([r.role, r.name, r.entry.budget, files, ", ".join(episodes) or "not measured", readme])
    return markdown_table(["role", "method", "budget", "results files", "episodes", "report"], body)


def plot_sr_by_setting(rows: Sequence[ShippedRow]) -> plt.Figure:
    """Grouped bars of SR (± standard error) per setting: the shipped student, teacher and best
    shipped baseline (its name above its bar), the paper's student as a marker; legend below."""
    cols = columns()
    student, teacher = _role(rows, "student"), _role(rows, "teacher")
    fig, ax = plt.subplots(figsize=(11, 5.4))
    width = 0.27
    series = [(student, "tab:blue", -width), (teacher, "tab:gray", 0.0)]
    for r, colour, dx in series:
        if r is None:
            continue
        ms = [r.measured.get(c.key) for c in cols]
        xs = [k + dx for k, m in enumerate(ms) if m is not None]
        srs = [m.summary.get("SR") or 0.0 for m in ms if m is not None]
        err = [m.summary.get("SR_se") or 0.0 for m in ms if m is not None]
        ax.bar(
            xs, srs, width, yerr=err, capsize=3, color=colour, label=f"shipped {r.role} [{r.entry.budget}]"
        )
    best = [(k, best_baseline(rows, c)) for k, c in enumerate(cols)]
    best = [(k, b) for k, b in best if b is not None]
    if best:
        ax.bar(
            [k + width for k, _ in best],
            [b[1].summary.get("SR") or 0.0 for _, b in best],
            width,
            yerr=[b[1].summary.get("SR_se") or 0.0 for _, b in best],
            capsize=3,
            color="tab:orange",
            label="best shipped baseline of the setting (budgets in the table)",
        )
        for k, (r, m) in best:
            top = (m.summary.get("SR") or 0.0) + (m.summary.get("SR_se") or 0.0) + 0.02
            ax.text(k + width, top, r.name.split(" (")[0], ha="center", va="bottom", fontsize=7, rotation=90)
    paper = [(k, f.SR) for k, c in enumerate(cols) if (f := paper_figures(PAPER_STUDENT, *c.key))]
    if paper:
        ax.scatter(
            [k - width for k, _ in paper],
            [v for _, v in paper],
            marker="D",
            color="black",
            zorder=3,
            label=f"the paper's student (Ours, {PAPER_STUDENT_BUDGET})",
        )
    ax.set_xticks(range(len(cols)))
    ax.set_xticklabels([c.name for c in cols])
    ax.set_ylim(0, 1.25)
    ax.set_ylabel("success rate (SR)")
    ax.set_title("SR by setting: Simple Room Nav-0..4 and Meta-2, then the unseen scenes")
    ax.grid(axis="y", alpha=0.3)
    fig.subplots_adjust(left=0.07, right=0.98, top=0.93, bottom=0.3)
    fig.legend(loc="lower center", ncol=1, fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.01))
    return fig


def headline_section(rows: Sequence[ShippedRow] | None, plot: str | None) -> list[str]:
    """The first section: the answer table, the figure, each paper table beside the shipped rows,
    their failures and budgets (``rows`` ``None``: the paper's tables alone)."""
    text = ["## The shipped methods beside the paper", ""]
    if rows is None:
        return [
            *text,
            f"No `{SHIPPED}` in this folder names the shipped methods: every row is in the history section.",
            "",
            *(line for t in PAPER_TABLES.values() for line in (f"### {t.title}", "", paper_markdown(t), "")),
        ]
    text += [
        "SR per setting (± standard error). Our runs are at a smaller budget than the paper's and "
        "are labelled with it wherever they appear; they never stand in for the paper's rows. "
        f"`{SHIPPED}` names the shipped methods.",
        "",
        answer_markdown(rows),
        "",
    ]
    if plot:
        text += [f"![SR by setting: shipped student, teacher and best baseline]({plot})", ""]
    for table in PAPER_TABLES.values():
        text += [f"### {table.title}", "", f"AR / EL / SR; the paper's {table.source}.", ""]
        text += [paper_table_markdown(table, rows), ""]
    text += [
        "### Failures and normalised reward of the shipped methods",
        "",
        "mislead (a distractor out-scored the target at the end), lost, Freq (distractors in view per "
        "step), and AR over the shipped teacher's AR in the same setting (the paper's normalisation).",
        "",
        failures_markdown(rows),
        "",
        "### The shipped methods and their budgets",
        "",
        shipped_list_markdown(rows),
        "",
    ]
    papers = {c.key for t in PAPER_TABLES.values() for c in t.columns}
    other = {
        f"{r.name} [{r.entry.budget}], {scene}, {setting}": m.summary
        for r in rows
        for (scene, setting), m in r.measured.items()
        if (scene, setting) not in papers
    }
    if other:
        text += [
            "Settings of the shipped methods in no paper table:",
            "",
            summary_markdown(other, "method, scene, setting"),
            "",
        ]
    return text


__all__ = [
    "SR_PLOT",
    "headline_section",
    "answer_markdown",
    "best_baseline",
    "columns",
    "failures_markdown",
    "paper_table_markdown",
    "plot_sr_by_setting",
    "shipped_list_markdown",
    "table_rows",
]
