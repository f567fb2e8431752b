"""Evaluate the two-stage baselines (OpenCV tracker + box controller) and write their tables.

    python -m sb3_avt.evaluate_baselines --tracker csrt --suite nav --episodes 100 --out results/baselines
    python -m sb3_avt.evaluate_baselines --tracker csrt --suite transfer --episodes 100 --out results/baselines
    python -m sb3_avt.evaluate_baselines --report --out results/baselines

Suites: ``nav`` runs ``--settings`` (default Nav-0..4) in the simple room and writes
``<out>/<tracker>_nav.json``; ``transfer`` runs the unseen scenes, Urban City with 4 distractors
(``urban/nav-4``) and Parking Lot with 2 (``parking/nav-2``), and writes ``<out>/<tracker>_transfer.json``.
Results already in a file for other settings are kept, so a suite can be finished in several runs.
The tracker observes the 120x120 image; its gains come from ``--gains`` (written by
``python -m sb3_avt.baselines.tune``, tuned on Nav-0 only). Episode ``i`` uses env seed ``seed + i``.
``--report`` writes ``<out>/README.md`` from the JSON files present. ``--videos DIR`` also replays
the first lost and mislead episodes of each setting into ``DIR/<tracker>/<scene>/``; with
``--videos-only`` it replays those of a suite already in ``<out>`` and evaluates nothing.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from sb3_avt.baselines.box_controller import load_gains
from sb3_avt.baselines.two_stage import PASSIVE_TRACKERS
from sb3_avt.common.cli import add_evaluation_arguments
from sb3_avt.envs.constants import MAX_STEPS
from sb3_avt.evaluation.report import print_table
from sb3_avt.evaluation.trackers import DEFAULT_GAINS
from sb3_avt.evaluation.two_stage_suite import (
    NAV_SETTINGS,
    SUITES,
    SuiteRun,
    replay_videos,
    run_suite,
    suite_runs,
    write_report,
)
from sb3_avt.evaluation.videos import add_video_arguments
from sb3_avt.measure.runner import EvaluationResult


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m sb3_avt.evaluate_baselines",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--tracker", choices=sorted(PASSIVE_TRACKERS), help="the passive tracker")
    p.add_argument("--suite", choices=SUITES, default="nav")
    p.add_argument(
        "--settings", nargs="+", default=list(NAV_SETTINGS), help="nav suite only (default: nav-0..4)"
    )
    add_evaluation_arguments(p, Path("results/baselines"))
    p.add_argument(
        "--max-steps", type=int, default=MAX_STEPS, help="episode limit (default: 500, the paper's)"
    )
    p.add_argument("--gains", type=Path, default=DEFAULT_GAINS)
    p.add_argument("--report", action="store_true", help="only write <out>/README.md from the JSON files")
    add_video_arguments(p)
    p.add_argument(
        "--videos-only",
        action="store_true",
        help="with --videos: replay the failures already in <out>/<tracker>_<suite>.json, evaluate nothing",
    )
    return p


def main(argv: list[str] | None = None) -> dict[str, EvaluationResult]:
    """Parse, evaluate a suite (or only write the report), print the table."""
    import cv2

    cv2.setNumThreads(1)  # one core each: OpenCV's thread pool would fight the other workers
    parser = _parser()
    args = parser.parse_args(argv)
    if args.report:
        write_report(args.out, args.gains)
        print(f"report written to {args.out / 'README.md'}")
        return {}
    if args.tracker is None:
        parser.error("--tracker is required unless --report")
    for flag, value in (("--episodes", args.episodes), ("--max-steps", args.max_steps)):
        if value < 1:
            parser.error(f"{flag} {value}: valid: a positive int")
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


if __name__ == "__main__":
    main()
