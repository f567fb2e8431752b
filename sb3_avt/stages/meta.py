"""The ``evaluate_meta`` stage: the meta tracker's table, the curriculum and the report of ``results/meta``.

:func:`make_parser` declares its options (``description``: the entry point's docstring, which
explains them); :func:`run` checks them and runs the chosen parts. ``python -m sb3_avt.evaluate_meta``
only parses and calls these.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from sb3_avt.baselines.follower import PrivilegedFollower
from sb3_avt.common.cli import add_evaluation_arguments, command_line, positive_int, stage_parser
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.envs.observations import TrackerView, game_spaces
from sb3_avt.evaluation.meta import (
    curriculum,
    curriculum_steps,
    meta_tracker_entry,
    meta_tracker_table,
    sb3_tracker,
)
from sb3_avt.measure.results import TableFile
from sb3_avt.pool.shipped import open_pool
from sb3_avt.reporting.meta_readme import merge_curriculum, write_report
from sb3_avt.reporting.tables import summary_markdown
from sb3_avt.stages.arguments import add_rules_arguments, rules_of

PARTS = ("table", "curriculum", "report")
CURRICULUM_TRACKERS = {"meta": "meta tracker", "follower": "privileged follower"}


def make_parser(description: str = __doc__) -> argparse.ArgumentParser:
    """The ``evaluate_meta`` stage's options, with ``description`` as the ``--help`` text."""
    parser = stage_parser("sb3_avt.evaluate_meta", description)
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
    add_rules_arguments(parser)  # the table's rules (the curriculum keeps the trained ones)
    parser.add_argument("--threads", type=positive_int, default=1, help="torch threads")
    return parser


def run(parser: argparse.ArgumentParser, args: argparse.Namespace, argv: list[str] | None = None) -> dict:
    """Check the parsed ``args`` (``parser.error`` on a bad one, before any work) and run the stage."""
    configure_torch(args.threads)
    command = command_line("sb3_avt.evaluate_meta", argv)
    progress = not args.no_progress
    result: dict[str, Any] = {}
    needs_meta = "table" in args.parts or ("curriculum" in args.parts and "meta" in args.curriculum_trackers)
    try:
        zoo = open_pool(args.zoo)
        zoo.verify(expect=game_spaces())  # a bad entry fails here, before any episode
        view = TrackerView()
        if needs_meta:
            entry = meta_tracker_entry(zoo)
            tracker = sb3_tracker(zoo, entry)
            view = TrackerView.of(tracker.observation_space)  # e.g. range readings: its env must give them
    except ValueError as e:  # ZooError is a ValueError: no pool, no meta tracker
        parser.error(str(e))
    if "table" in args.parts:
        table = meta_tracker_table(
            tracker,
            zoo,
            args.episodes,
            seed=args.seed,
            progress=progress,
            view=view,
            **rules_of(args),
        )
        TableFile.of(
            {
                "tracker": entry.file,
                "step": entry.step,
                "episodes": args.episodes,
                "seed": args.seed,
                **rules_of(args),
                **view.readings(),
                "command": command,
                "rows": table,
            },
        ).write(args.out / "meta_tracker.json")
        print(summary_markdown(table))
        result["table"] = table
    if "curriculum" in args.parts:
        trackers = {
            CURRICULUM_TRACKERS[k]: (tracker if k == "meta" else PrivilegedFollower())
            for k in args.curriculum_trackers
        }
        steps = curriculum_steps(zoo, args.curriculum_points)
        rows = curriculum(
            trackers,
            zoo,
            steps,
            args.curriculum_episodes,
            seed=args.seed,
            progress=progress,
            view=view,
        )
        meta = {
            "episodes": args.curriculum_episodes,
            "num_distractors": 2,
            "seed": args.seed,
            "command": command,
        }
        merge_curriculum(args.out / "curriculum.json", rows, meta)
        result["curriculum"] = rows
    if "report" in args.parts:
        print(write_report(args.out, args.zoo))
    return result
