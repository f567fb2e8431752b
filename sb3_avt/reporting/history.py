"""The report's history section: every row that is no shipped method's, and every study folder.

Earlier recipes, continuations, other "in view" rules and pilots keep their detail in their own
folders' READMEs; here they are one compact table (SR per setting of the paper's tables, each row
named with its budget as its results file labels it, and its folder) and one list linking each
study folder's README with its headline.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from sb3_avt.evaluation.paper import method
from sb3_avt.reporting.comparison import Measured
from sb3_avt.reporting.headline import columns
from sb3_avt.reporting.shipped import ShippedRow, is_shipped
from sb3_avt.reporting.tables import markdown_table, value_se


def folder_of(source: str) -> str:
    """The study folder of a results file (its first path part; ``"."`` for a file at the top)."""
    parts = Path(source).parts
    return parts[0] if len(parts) > 1 else "."


def history_rows(measured: Sequence[Measured], rows: Sequence[ShippedRow] | None) -> list[Measured]:
    """The measured rows that are no shipped method's (all of them without a shipped list)."""
    return [m for m in measured if rows is None or not is_shipped(rows, m)]


def history_table(measured: Sequence[Measured]) -> str:
    """SR (± se) per paper column, one row per folder and method; other settings counted at the end."""
    cols = columns()
    keys = {c.key for c in cols}
    groups: dict[tuple[str, str], dict[tuple[str, str], Measured]] = {}
    for m in measured:
        groups.setdefault((folder_of(m.source), m.method), {})[(m.scene, m.setting)] = m
    body = []
    for (folder, key), by in sorted(groups.items()):
        cells = [
            value_se(m.summary.get("SR"), "{:.2f}", m.summary.get("SR_se")) if (m := by.get(c.key)) else "-"
            for c in cols
        ]
        other = sorted(f"{s}/{t}" for s, t in by if (s, t) not in keys)
        body.append([f"[{folder}]({folder}/)", method(key).name, *cells, ", ".join(other) or "-"])
    return markdown_table(
        ["folder", "method (budget)", *(f"SR {c.name}" for c in cols), "other settings"], body
    )


def _headline(readme: Path) -> str:
    for line in readme.read_text().splitlines():
        if line.startswith("# "):
            return line[2:].strip()
    return "-"


def study_folders_markdown(root: Path) -> str:
    """One line per folder of ``root`` with a README: a link and the README's first heading."""
    lines = [
        f"- [{p.parent.name}/]({p.parent.name}/README.md): {_headline(p)}"
        for p in sorted(root.glob("*/README.md"))
    ]
    return "\n".join(lines) if lines else "No study folder has a README yet."


__all__ = ["folder_of", "history_rows", "history_table", "study_folders_markdown"]
