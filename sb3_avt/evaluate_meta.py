"""Evaluate the meta stage: the meta tracker's table and the curriculum of the pool.

    python -m sb3_avt.evaluate_meta --zoo zoo/meta --out results/meta [--episodes 100]

Writes to ``--out``: ``meta_tracker.json`` (Nav-0..4 and Meta-2, AR / EL / SR, mislead / lost,
Freq), ``curriculum.json`` and ``curriculum.png`` (for pool snapshots at increasing steps: the
snapshot team's distractors in view and the SR of the meta tracker and of the privileged
follower), and ``README.md`` with the tables and the commands that made them. Actions are sampled
from the policies, as the SPEC's evaluation does.

The work splits into parts that can run in separate processes (one core each) and then be
assembled: ``--parts table``, ``--parts curriculum --curriculum-trackers follower`` (needs no meta
tracker, so it can run while the tracker is still being fine-tuned), ``--parts report``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from sb3_avt.common.cli import add_evaluation_arguments, command_line, positive_int
from sb3_avt.common.config_io import write_atomic
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.envs.constants import VISIBILITY_RULES
from sb3_avt.evaluation.meta import (
    curriculum,
    meta_tracker_entry,
    meta_tracker_table,
    plot_curriculum,
    sb3_tracker,
)
from sb3_avt.evaluation.report import markdown_table, write_json
from sb3_avt.policies.follower import PrivilegedFollower
from sb3_avt.pool.shipped import resolve_pool
from sb3_avt.pool.zoo import Zoo

PARTS = ("table", "curriculum", "report")
CURRICULUM_TRACKERS = {"meta": "meta tracker", "follower": "privileged follower"}


def _curriculum_steps(zoo: Zoo, points: int) -> list[int]:
    steps = sorted({e.step for e in zoo.entries("target")} & {e.step for e in zoo.entries("distractor")})
    if len(steps) <= points:
        return steps
    picks = np.unique(np.round(np.linspace(0, len(steps) - 1, points)).astype(int))
    return [steps[k] for k in picks]


def _read(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.exists() else None


def _merge_curriculum(path: Path, rows: list[dict[str, Any]], meta: dict[str, Any]) -> None:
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


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(
        prog="python -m sb3_avt.evaluate_meta",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--zoo", default="zoo/meta", help="the pool written by train_meta / finetune_tracker")
    add_evaluation_arguments(parser, Path("results/meta"))
    parser.add_argument(
        "--parts", nargs="+", choices=PARTS, default=list(PARTS), help="what to do (default: all)"
    )
    parser.add_argument(
        "--curriculum-episodes", type=positive_int, default=50, help="episodes per snapshot and tracker"
    )
    parser.add_argument(
        "--curriculum-points", type=positive_int, default=9, help="pool snapshots in the curriculum"
    )
    parser.add_argument(
        "--curriculum-trackers",
        nargs="+",
        choices=sorted(CURRICULUM_TRACKERS),
        default=sorted(CURRICULUM_TRACKERS),
        help="trackers of the curriculum",
    )
    parser.add_argument(
        "--visibility",
        choices=VISIBILITY_RULES,
        default="rays",
        help="the table's 'in view' rule: rays (default, as trained) or pixels (what the image shows)",
    )
    parser.add_argument("--threads", type=positive_int, default=1, help="torch threads")
    args = parser.parse_args(argv)
    configure_torch(args.threads)
    command = command_line("sb3_avt.evaluate_meta", argv)
    progress = not args.no_progress
    result: dict[str, Any] = {}
    needs_meta = "table" in args.parts or ("curriculum" in args.parts and "meta" in args.curriculum_trackers)
    try:
        zoo = Zoo.open(resolve_pool(args.zoo))
        zoo.verify()  # a bad entry fails here, before any episode
        if needs_meta:
            entry = meta_tracker_entry(zoo)
            tracker = sb3_tracker(zoo, entry)
    except ValueError as e:  # ZooError is a ValueError: no pool, no meta tracker
        parser.error(str(e))
    if "table" in args.parts:
        table = meta_tracker_table(
            tracker, zoo, args.episodes, seed=args.seed, progress=progress, visibility=args.visibility
        )
        write_json(
            args.out / "meta_tracker.json",
            {
                "tracker": entry.file,
                "step": entry.step,
                "episodes": args.episodes,
                "seed": args.seed,
                "visibility": args.visibility,
                "command": command,
                "rows": table,
            },
        )
        print(markdown_table(table))
        result["table"] = table
    if "curriculum" in args.parts:
        trackers = {
            CURRICULUM_TRACKERS[k]: (tracker if k == "meta" else PrivilegedFollower())
            for k in args.curriculum_trackers
        }
        steps = _curriculum_steps(zoo, args.curriculum_points)
        rows = curriculum(trackers, zoo, steps, args.curriculum_episodes, seed=args.seed, progress=progress)
        meta = {
            "episodes": args.curriculum_episodes,
            "num_distractors": 2,
            "seed": args.seed,
            "command": command,
        }
        _merge_curriculum(args.out / "curriculum.json", rows, meta)
        result["curriculum"] = rows
    if "report" in args.parts:
        print(write_report(args.out, args.zoo))
    return result


if __name__ == "__main__":
    main()
