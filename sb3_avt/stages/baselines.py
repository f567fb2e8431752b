"""The ``evaluate_baselines`` stage: a two-stage baseline (passive tracker + box controller) in a suite of settings.

:func:`make_parser` declares its options (``description``: the entry point's docstring); :func:`run`
checks them, evaluates the suite (or only writes the report, or only the failure videos) and prints
the table. ``python -m sb3_avt.evaluate_baselines`` only parses and calls these.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from sb3_avt.baselines.follow_controller import DEFAULT_FOLLOW_GAINS
from sb3_avt.baselines.two_stage import TWO_STAGE_TRACKERS
from sb3_avt.common.cli import add_evaluation_arguments, stage_parser
from sb3_avt.evaluation.trackers import DEFAULT_GAINS
from sb3_avt.evaluation.two_stage_suite import (
    CONTROLLERS,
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
    p.add_argument(
        "--tracker", choices=TWO_STAGE_TRACKERS, help="the passive tracker (oracle: the true box, ours only)"
    )
    p.add_argument(
        "--controller",
        choices=CONTROLLERS,
        default="box",
        help="box: the paper's, gains per tracker (--gains); follow: keeps the distance too, one for "
        "every tracker (--follow-gains); files <tracker>_<suite>.json / <tracker>_follow_<suite>.json",
    )
    p.add_argument("--suite", choices=SUITES, default="nav")
    p.add_argument(
        "--settings", nargs="+", default=list(NAV_SETTINGS), help="nav suite only (default: nav-0..4)"
    )
    add_evaluation_arguments(p, Path("results/baselines"))
    add_rules_arguments(p, ["max_steps"])
    p.add_argument("--gains", type=Path, default=DEFAULT_GAINS)
    p.add_argument("--follow-gains", type=Path, default=DEFAULT_FOLLOW_GAINS)
    p.add_argument(
        "--nanotrack-weights",
        type=Path,
        help="NanoTrack's ONNX folder (default: $SB3_AVT_NANOTRACK, else ../shared/third_party/nanotrack)",
    )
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
        write_report(args.out, args.gains, args.follow_gains)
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
        args.controller,
        args.follow_gains,
        args.nanotrack_weights,
    )
    try:
        suite_runs(run.suite, run.settings)
        run.make_tracker(*run.load_controller())  # missing gains or weights: one line, exit 2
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
    print_table(
        results,
        title=f"two-stage {args.tracker} + {args.controller}, {args.episodes} episodes, seed {args.seed}",
    )
    return results
