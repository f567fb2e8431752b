"""Cells and Markdown tables, written once for every report of the project, and the tables of
evaluation summaries (Markdown, plain text, rich).

Example:
    >>> value_se(0.5, "{:.2f}", 0.05)
    '0.50 ± 0.05'
    >>> print(markdown_table(["setting", "SR"], [["Nav-0", "1.00"]]))
    | setting | SR |
    |---|---|
    | Nav-0 | 1.00 |
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from sb3_avt.measure.results import Results

#: The columns of a summary table and their formats.
COLUMNS = (
    ("AR", "{:.1f}"),
    ("EL", "{:.0f}"),
    ("SR", "{:.2f}"),
    ("mislead", "{:.2f}"),
    ("lost", "{:.2f}"),
    ("Freq", "{:.2f}"),
)


def value_se(value: Any, fmt: str = "{:.2f}", se: Any = None, missing: str = "-") -> str:
    """``value`` formatted with ``fmt``, then `` ± se`` in the same format when ``se`` is given and
    non-zero; ``missing`` for a value of ``None``."""
    if value is None:
        return missing
    return fmt.format(value) + (" ± " + fmt.format(se) if se else "")


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A Markdown table: the header, the separator and one line per row of cells."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _cell(summary: Mapping[str, Any], key: str, fmt: str) -> str:
    se = summary.get(f"{key}_se") if key in ("AR", "SR") else None
    return value_se(summary.get(key), fmt, se)


def summary_markdown(
    rows: Mapping[str, Mapping[str, Any]], label: str = "setting", extra: Sequence[str] = ()
) -> str:
    """A Markdown table, one row per key of ``rows`` (each a :func:`~sb3_avt.measure.metrics.summarise` dict)."""
    header = [label, *(c for c, _ in COLUMNS), "episodes", *extra]
    cells = [
        [str(name), *(_cell(s, c, f) for c, f in COLUMNS), str(s.get("episodes", "-"))]
        + [str(s.get(e, "-")) for e in extra]
        for name, s in rows.items()
    ]
    return markdown_table(header, cells)


def _summaries(results: Results) -> dict[str, Mapping[str, Any]]:
    if isinstance(results, Mapping):
        return {name: getattr(r, "summary", r) for name, r in results.items()}
    return {r.setting: r.summary for r in results}


def table_rows(results: Results) -> tuple[list[str], list[list[str]]]:
    """Header and string rows (one per setting) of the results table.

    Args:
        results: :class:`~sb3_avt.measure.runner.EvaluationResult` objects (a sequence, or a
            mapping by name), or a mapping of names to :func:`~sb3_avt.measure.metrics.summarise` dicts.
    """
    header = ["setting", *(c for c, _ in COLUMNS), "episodes"]
    rows = [
        [str(name), *(_cell(s, c, f) for c, f in COLUMNS), str(s.get("episodes", "-"))]
        for name, s in _summaries(results).items()
    ]
    return header, rows


def format_table(results: Results, title: str | None = None) -> str:
    """A plain-text table of AR, EL, SR, mislead, lost and Freq per setting (± standard errors)."""
    header, rows = table_rows(results)
    widths = [max(len(row[k]) for row in [header, *rows]) for k in range(len(header))]

    def line(cells: list[str]) -> str:
        return "  ".join(
            c.ljust(w) if k == 0 else c.rjust(w) for k, (c, w) in enumerate(zip(cells, widths, strict=True))
        )

    out = [title] if title else []
    out += [line(header), "  ".join("-" * w for w in widths), *(line(r) for r in rows)]
    return "\n".join(out)


def print_table(results: Results, title: str | None = None) -> None:
    """Print the results table with ``rich`` when it is installed, else as plain text."""
    try:
        from rich.console import Console
        from rich.table import Table
    except ImportError:  # pragma: no cover - rich is a dependency
        print(format_table(results, title))
        return
    header, rows = table_rows(results)
    table = Table(title=title)
    for k, name in enumerate(header):
        table.add_column(name, justify="left" if k == 0 else "right")
    for row in rows:
        table.add_row(*row)
    Console().print(table)
