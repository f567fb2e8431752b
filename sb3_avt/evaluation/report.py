"""Tables of evaluation summaries (Markdown, plain text, rich) and JSON results written atomically."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sb3_avt.common.config_io import write_atomic
from sb3_avt.common.tables import markdown_table as _markdown
from sb3_avt.common.tables import value_se
from sb3_avt.measure.runner import EvaluationResult

#: Version of the results files written by :func:`save_results`.
FORMAT_VERSION = 1
COLUMNS = (
    ("AR", "{:.1f}"),
    ("EL", "{:.0f}"),
    ("SR", "{:.2f}"),
    ("mislead", "{:.2f}"),
    ("lost", "{:.2f}"),
    ("Freq", "{:.2f}"),
)

Results = Mapping[str, EvaluationResult] | Mapping[str, Mapping[str, Any]] | Sequence[EvaluationResult]


def _cell(summary: Mapping[str, Any], key: str, fmt: str) -> str:
    se = summary.get(f"{key}_se") if key in ("AR", "SR") else None
    return value_se(summary.get(key), fmt, se)


def markdown_table(
    rows: Mapping[str, Mapping[str, Any]], label: str = "setting", extra: Sequence[str] = ()
) -> str:
    """A Markdown table, one row per key of ``rows`` (each a :func:`~sb3_avt.measure.metrics.summarise` dict)."""
    header = [label, *(c for c, _ in COLUMNS), "episodes", *extra]
    cells = [
        [str(name), *(_cell(s, c, f) for c, f in COLUMNS), str(s.get("episodes", "-"))]
        + [str(s.get(e, "-")) for e in extra]
        for name, s in rows.items()
    ]
    return _markdown(header, cells)


def write_json(path: str | Path, data: Any) -> None:
    """``data`` as indented JSON at ``path``, atomically."""
    write_atomic(Path(path), json.dumps(data, indent=2, default=float) + "\n")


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


def save_results(results: Results, path: str | Path, metadata: Mapping[str, Any] | None = None) -> None:
    """Write evaluation results and ``metadata`` (command, seed, tracker, ...) to one JSON file, atomically.

    The file holds ``{"format_version": 1, "metadata": {...}, "results": {setting: result}}``, each
    result as :meth:`~sb3_avt.measure.runner.EvaluationResult.to_dict` gives it.
    """
    items = results.values() if isinstance(results, Mapping) else results
    payload = {
        "format_version": FORMAT_VERSION,
        "metadata": dict(metadata or {}),
        "results": {r.setting: r.to_dict() for r in items},
    }
    write_json(path, payload)


def load_results(path: str | Path) -> tuple[dict[str, EvaluationResult], dict[str, Any]]:
    """Results keyed by setting, and the metadata, from a file written by :func:`save_results`."""
    payload = json.loads(Path(path).read_text())
    version = payload.get("format_version") if isinstance(payload, dict) else None
    if version != FORMAT_VERSION:
        raise ValueError(f"{path}: results format_version {version!r} not supported; valid: {FORMAT_VERSION}")
    results = {name: EvaluationResult.from_dict(r) for name, r in payload["results"].items()}
    return results, dict(payload.get("metadata", {}))
