"""The meta stage's results folder: the curriculum's rows, their plot, and the README.

``python -m sb3_avt.evaluate_meta`` measures (:mod:`sb3_avt.evaluation.meta`) and writes
``meta_tracker.json`` and ``curriculum.json``; :func:`write_report` renders ``README.md`` and
``curriculum.png`` from whichever of them is present.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sb3_avt.common.config_io import write_atomic
from sb3_avt.measure.results import CurriculumFile, Document, TableFile
from sb3_avt.reporting.tables import summary_markdown

__all__ = ["merge_curriculum", "plot_curriculum", "write_report"]


def plot_curriculum(rows: Sequence[Mapping[str, Any]], title: str = "Curriculum of the pool") -> plt.Figure:
    """Freq and SR against the snapshot step, one line per tracker."""
    fig, (ax_f, ax_s) = plt.subplots(1, 2, figsize=(10, 4))
    for name in dict.fromkeys(r["tracker"] for r in rows):
        mine = [r for r in rows if r["tracker"] == name]
        x = [r["step"] / 1e6 for r in mine]
        ax_f.plot(x, [r["Freq"] for r in mine], marker="o", label=name)
        ax_s.errorbar(
            x,
            [r["SR"] for r in mine],
            yerr=[r.get("SR_se") or 0.0 for r in mine],
            marker="o",
            capsize=3,
            label=name,
        )
    ax_f.set_xlabel("pool snapshot (M interactions)")
    ax_f.set_ylabel("distractors in view per step")
    ax_s.set_xlabel("pool snapshot (M interactions)")
    ax_s.set_ylabel("success rate")
    ax_s.set_ylim(-0.05, 1.05)
    for ax in (ax_f, ax_s):
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def _read(path: Path, kind: type[Document]) -> dict[str, Any] | None:
    """The file at ``path`` as one flat dict (fields and extra keys), if there is one."""
    if not path.exists():
        return None
    document = kind.read(path)
    return document.to_dict()  # the fields and the extra keys side by side, as on disk


def merge_curriculum(path: Path, rows: list[dict[str, Any]], meta: dict[str, Any]) -> None:
    """Add rows to ``curriculum.json``, replacing rows of the same (step, tracker)."""
    old = _read(path, CurriculumFile) or {"rows": [], "commands": []}
    keys = {(r["step"], r["tracker"]) for r in rows}
    kept = [r for r in old["rows"] if (r["step"], r["tracker"]) not in keys]
    merged = sorted(kept + rows, key=lambda r: (r["tracker"], r["step"]))
    commands = [*old.get("commands", []), meta["command"]]
    CurriculumFile.of({**meta, "rows": merged, "commands": commands}).write(path)


def write_report(out: Path, zoo_path: str) -> str:
    """``README.md`` and ``curriculum.png`` from the JSON files present in ``out``."""
    text = ["# Meta stage results", "", f"Pool: `{zoo_path}`. Actions sampled from the policies.", ""]
    table = _read(out / "meta_tracker.json", TableFile)
    if table is not None:
        text += [
            "## The meta tracker",
            "",
            f"`{table['command']}`: tracker `{table['tracker']}`, {table['episodes']} episodes per setting; "
            "Meta-x teams drawn uniformly from the whole pool per episode.",
            "",
            summary_markdown(table["rows"]),
            "",
        ]
    cur = _read(out / "curriculum.json", CurriculumFile)
    if cur is not None:
        fig = plot_curriculum(cur["rows"], title="Curriculum: pool snapshot teams (target + 2 distractors)")
        fig.savefig(out / "curriculum.png", dpi=110)
        text += [
            f"## Curriculum: snapshot teams of the pool (Meta-2, {cur['episodes']} episodes each)",
            "",
            "Made by " + "; ".join(f"`{c}`" for c in cur["commands"]) + ".",
            "",
            "![curriculum](curriculum.png)",
            "",
        ]
        by_tracker: dict[str, dict[str, Any]] = {}
        for r in cur["rows"]:
            by_tracker.setdefault(r["tracker"], {})[f"{r['step']:,}"] = r
        for name, rows in by_tracker.items():
            text += [f"### {name}", "", summary_markdown(rows, label="snapshot step"), ""]
    report = "\n".join(text)
    write_atomic(out / "README.md", report)
    return report
