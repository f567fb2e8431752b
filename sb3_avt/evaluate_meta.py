"""Evaluate the meta stage: the meta tracker's table and the curriculum of the pool.

    python -m sb3_avt.evaluate_meta --zoo zoo/meta --out results/meta [--episodes 100]

Writes to ``--out``: ``meta_tracker.json`` (Nav-0..4 and Meta-2, AR / EL / SR, mislead / lost,
Freq), ``curriculum.json`` and ``curriculum.png`` (for pool snapshots at increasing steps: the
snapshot team's distractors in view and the SR of the meta tracker and of the privileged
follower), and ``README.md`` with both tables and the command that made them. Actions are
sampled from the policies, as the SPEC's evaluation does.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch as th

from sb3_avt.common.config_io import write_atomic
from sb3_avt.evaluation.follower import PrivilegedFollower
from sb3_avt.evaluation.meta import (
    curriculum,
    meta_tracker_entry,
    meta_tracker_table,
    plot_curriculum,
    sb3_tracker,
)
from sb3_avt.evaluation.report import markdown_table, write_json
from sb3_avt.selfplay.zoo import Zoo


def _curriculum_steps(zoo: Zoo, points: int) -> list[int]:
    steps = sorted({e.step for e in zoo.entries("target")} & {e.step for e in zoo.entries("distractor")})
    if len(steps) <= points:
        return steps
    picks = np.unique(np.round(np.linspace(0, len(steps) - 1, points)).astype(int))
    return [steps[k] for k in picks]


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--zoo", default="zoo/meta", help="the pool written by train_meta / finetune_tracker")
    parser.add_argument("--out", type=Path, default=Path("results/meta"), help="output folder")
    parser.add_argument("--episodes", type=int, default=100, help="episodes per setting")
    parser.add_argument(
        "--curriculum-episodes", type=int, default=50, help="episodes per snapshot and tracker"
    )
    parser.add_argument("--curriculum-points", type=int, default=9, help="pool snapshots in the curriculum")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    th.set_num_threads(args.threads)
    zoo = Zoo.open(args.zoo)
    entry = meta_tracker_entry(zoo)
    tracker = sb3_tracker(zoo, entry)
    progress = not args.no_progress
    table = meta_tracker_table(tracker, zoo, args.episodes, seed=args.seed, progress=progress)
    name = f"meta tracker ({entry.file})"
    write_json(
        args.out / "meta_tracker.json",
        {"tracker": name, "episodes": args.episodes, "seed": args.seed, "rows": table},
    )
    steps = _curriculum_steps(zoo, args.curriculum_points)
    rows = curriculum(
        {"meta tracker": tracker, "privileged follower": PrivilegedFollower()},
        zoo,
        steps,
        args.curriculum_episodes,
        seed=args.seed,
        progress=progress,
    )
    write_json(
        args.out / "curriculum.json",
        {"episodes": args.curriculum_episodes, "num_distractors": 2, "rows": rows},
    )
    fig = plot_curriculum(
        rows, title=f"Curriculum of {zoo.root.name}: snapshot teams (target + 2 distractors)"
    )
    fig.savefig(args.out / "curriculum.png", dpi=110)
    command = " ".join(["python -m sb3_avt.evaluate_meta", *(argv if argv is not None else sys.argv[1:])])
    by_tracker = {}
    for r in rows:
        by_tracker.setdefault(r["tracker"], {})[f"{r['step']:,}"] = r
    text = [
        "# Meta stage results",
        "",
        f"Made by `{command}` from the pool `{args.zoo}`; tracker `{entry.file}` (step {entry.step:,}).",
        f"{args.episodes} episodes per setting, actions sampled from the policy; Meta-x teams drawn uniformly from the pool.",
        "",
        "## The meta tracker",
        "",
        markdown_table(table),
        "",
        f"## Curriculum: snapshot teams of the pool (Meta-2, {args.curriculum_episodes} episodes each)",
        "",
        "![curriculum](curriculum.png)",
        "",
    ]
    for tracker_name, tr_rows in by_tracker.items():
        text += [f"### {tracker_name}", "", markdown_table(tr_rows, label="snapshot step"), ""]
    write_atomic(args.out / "README.md", "\n".join(text))
    print(markdown_table(table))
    for tracker_name, tr_rows in by_tracker.items():
        print(f"\n{tracker_name}\n" + markdown_table(tr_rows, label="snapshot step"))
    return {"table": table, "curriculum": rows}


if __name__ == "__main__":
    main()
