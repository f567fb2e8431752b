"""Cells and Markdown tables, written once for every report of the project.

Example:
    >>> value_se(0.5, "{:.2f}", 0.05)
    '0.50 ± 0.05'
    >>> print(markdown_table(["setting", "SR"], [["Nav-0", "1.00"]]))
    | setting | SR |
    |---|---|
    | Nav-0 | 1.00 |
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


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
