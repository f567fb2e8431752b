"""Tables of evaluation summaries: Markdown for results files, and JSON written atomically."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sb3_avt.common.config_io import write_atomic

COLUMNS = (("AR", "{:.1f}"), ("EL", "{:.0f}"), ("SR", "{:.2f}"), ("mislead", "{:.2f}"), ("lost", "{:.2f}"), ("Freq", "{:.2f}"))


def _cell(summary: Mapping[str, Any], key: str, fmt: str) -> str:
    value = summary.get(key)
    if value is None:
        return "-"
    text = fmt.format(value)
    se = summary.get(f"{key}_se")
    if key in ("AR", "SR") and se:
        text += " ± " + fmt.format(se)
    return text


def markdown_table(rows: Mapping[str, Mapping[str, Any]], label: str = "setting", extra: Sequence[str] = ()) -> str:
    """A Markdown table, one row per key of ``rows`` (each a :func:`~sb3_avt.evaluation.metrics.summarise` dict)."""
    header = [label, *(c for c, _ in COLUMNS), "episodes", *extra]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name, s in rows.items():
        cells = [str(name), *(_cell(s, c, f) for c, f in COLUMNS), str(s.get("episodes", "-"))]
        cells += [str(s.get(e, "-")) for e in extra]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_json(path: str | Path, data: Any) -> None:
    """``data`` as indented JSON at ``path``, atomically."""
    write_atomic(Path(path), json.dumps(data, indent=2, default=float) + "\n")
