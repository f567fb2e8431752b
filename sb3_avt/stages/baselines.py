"""The ``evaluate_baselines`` stage: a two-stage baseline (OpenCV tracker + box controller) in a suite of settings.

:func:`make_parser` declares its options (``description``: the entry point's docstring); :func:`run`
checks them, evaluates the suite (or only writes the report, or only the failure videos) and prints
the table. ``python -m sb3_avt.evaluate_baselines`` only parses and calls these.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from sb3_avt.baselines.box_controller import load_gains
from sb3_avt.baselines.two_stage import PASSIVE_TRACKERS
from sb3_avt.common.cli import add_evaluation_arguments, stage_parser
from sb3_avt.evaluation.trackers import DEFAULT_GAINS
from sb3_avt.evaluation.two_stage_suite import (
    NAV_SETTINGS,
    SUITES,
    SuiteRun,
    replay_videos,
    run_suite,
    suite_runs,
)
from sb3_avt.evaluation.videos import add_video_arguments
from sb3_avt.reporting.tables import print_table
from sb3_avt.reporting.two_stage_readme import write_report
from sb3_avt.stages.arguments import add_rules_arguments


def make_parser(description: str = __doc__) -> argparse.ArgumentParser:
    """The ``evaluate_baselines`` stage's options, with ``description`` as the ``--help`` text."""
    p = stage_parser("sb3_avt.evaluate_baselines", description)
    p.add_argument("--tracker", choices=sorted(PASSIVE_TRACKERS), help="the passive tracker")
    p.add_argument("--suite", choices=SUITES, default="nav")
    p.add_argument(
        "--settings", nargs="+", default=list(NAV_SETTINGS), help="nav suite only (default: nav-0..4)"
    )
    add_evaluation_arguments(p, Path("results/baselines"))
    add_rules_arguments(p, ["max_steps"])
    p.add_argument("--gains", type=Path, default=DEFAULT_GAINS)
    p.add_argument("--report", action="store_true", help="only write <out>/README.md from the JSON files")
    add_video_arguments(p)
    p.add_argument(
        "--videos-only",
        action="store_true",
        help="with --videos: replay the failures already in <out>/<tracker>_<suite>.json, evaluate nothing",
    )
    return p


def run(parser: argparse.ArgumentParser, args: argparse.Namespace, argv: list[str] | None = None) -> dict:
    """Check the parsed ``args`` (``parser.error`` on a bad one, before any work) and run the stage."""
    import cv2

    cv2.setNumThreads(1)  # one core each: OpenCV's thread pool would fight the other workers
    if args.report:
        write_report(args.out, args.gains)
        print(f"report written to {args.out / 'README.md'}")
        return {}
    if args.tracker is None:
        parser.error("--tracker is required unless --report")
    run = SuiteRun(
        args.tracker,
        args.suite,
        tuple(args.settings),
        args.out,
        args.gains,
        args.episodes,
        args.seed,
        args.max_steps,
        args.videos,
        args.videos_per_kind,
        not args.no_progress,
    )
    try:
        suite_runs(run.suite, run.settings)
        load_gains(run.gains, run.tracker)
    except ValueError as e:
        parser.error(str(e))
    if args.videos_only:
        if args.videos is None:
            parser.error("--videos-only needs --videos DIR")
        try:
            replay_videos(run)
        except ValueError as e:
            parser.error(str(e))
        return {}
    command = shlex.join(
        ["python", "-m", "sb3_avt.evaluate_baselines", *(argv if argv is not None else sys.argv[1:])]
    )
    results = run_suite(run, command)
    print_table(results, title=f"two-stage {args.tracker}, {args.episodes} episodes, seed {args.seed}")
    return results
