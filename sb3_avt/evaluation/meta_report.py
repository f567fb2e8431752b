"""The meta stage's results folder: the curriculum's snapshot steps and rows, and its README.

``python -m sb3_avt.evaluate_meta`` measures (:mod:`sb3_avt.evaluation.meta`) and writes
``meta_tracker.json`` and ``curriculum.json``; :func:`write_report` renders ``README.md`` and
``curriculum.png`` from whichever of them is present.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from sb3_avt.common.config_io import write_atomic
from sb3_avt.evaluation.meta import plot_curriculum
from sb3_avt.evaluation.report import markdown_table, write_json
from sb3_avt.pool.zoo import Zoo

__all__ = ["curriculum_steps", "merge_curriculum", "write_report"]


def curriculum_steps(zoo: Zoo, points: int) -> list[int]:
    """Up to ``points`` pool steps holding both a target and a distractor snapshot, evenly spread."""
    steps = sorted({e.step for e in zoo.entries("target")} & {e.step for e in zoo.entries("distractor")})
    if len(steps) <= points:
        return steps
    picks = np.unique(np.round(np.linspace(0, len(steps) - 1, points)).astype(int))
    return [steps[k] for k in picks]


def _read(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.exists() else None


def merge_curriculum(path: Path, rows: list[dict[str, Any]], meta: dict[str, Any]) -> None:
    """Add rows to ``curriculum.json``, replacing rows of the same (step, tracker)."""
    old = _read(path) or {"rows": [], "commands": []}
    keys = {(r["step"], r["tracker"]) for r in rows}
    kept = [r for r in old["rows"] if (r["step"], r["tracker"]) not in keys]
    merged = sorted(kept + rows, key=lambda r: (r["tracker"], r["step"]))
    write_json(path, {**meta, "rows": merged, "commands": [*old.get("commands", []), meta["command"]]})


def write_report(out: Path, zoo_path: str) -> str:
    """``README.md`` and ``curriculum.png`` from the JSON files present in ``out``."""
    text = ["# Meta stage results", "", f"Pool: `{zoo_path}`. Actions sampled from the policies.", ""]
    table = _read(out / "meta_tracker.json")
    if table is not None:
        text += [
            "## The meta tracker",
            "",
            f"`{table['command']}`: tracker `{table['tracker']}`, {table['episodes']} episodes per setting; "
            "Meta-x teams drawn uniformly from the whole pool per episode.",
            "",
            markdown_table(table["rows"]),
            "",
        ]
    cur = _read(out / "curriculum.json")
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
            text += [f"### {name}", "", markdown_table(rows, label="snapshot step"), ""]
    report = "\n".join(text)
    write_atomic(out / "README.md", report)
    return report
