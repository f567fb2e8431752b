"""The ``adversarial_test`` stage: frozen trackers against target and distractors that learn to beat them.

:func:`make_parser` declares its options (``description``: the entry point's docstring, which
explains them); :func:`run` checks them and runs every seed of every tracker (here or as Ray
tasks), or combines earlier runs into one plot. ``python -m sb3_avt.adversarial_test`` only
parses and calls these.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from sb3_avt.adversarial.config import AdversarialConfig
from sb3_avt.adversarial.ray_tasks import RaySeedTasks
from sb3_avt.adversarial.runs import RESULTS, combine, new_payload, run_trackers
from sb3_avt.baselines.follow_controller import DEFAULT_FOLLOW_GAINS
from sb3_avt.common.cli import (
    add_backend_arguments,
    add_config_arguments,
    command_line,
    load_config,
    output_folder,
    stage_parser,
)
from sb3_avt.envs.observations import game_spaces
from sb3_avt.evaluation.trackers import DEFAULT_GAINS, TRACKER_NAMES, resolve_tracker
from sb3_avt.measure.results import AdversarialFile
from sb3_avt.pool.shipped import open_pool
from sb3_avt.reporting.adversarial_readme import write_report


def make_parser(description: str = __doc__) -> argparse.ArgumentParser:
    """The ``adversarial_test`` stage's options, with ``description`` as the ``--help`` text."""
    parser = stage_parser("sb3_avt.adversarial_test", description)
    parser.add_argument(
        "--tracker",
        dest="trackers",
        action="append",
        metavar="NAME",
        help=f"{' | '.join(TRACKER_NAMES)} | PATH.zip; repeatable (default: meta)",
    )
    parser.add_argument("--zoo", default="zoo/meta", help="the pool of meta policies (default: zoo/meta)")
    parser.add_argument(
        "--gains",
        type=Path,
        default=DEFAULT_GAINS,
        help=f"two-stage trackers' gains (default: {DEFAULT_GAINS})",
    )
    parser.add_argument(
        "--follow-gains",
        type=Path,
        default=DEFAULT_FOLLOW_GAINS,
        help=f"the follow controller of nanotrack and oracle (default: {DEFAULT_FOLLOW_GAINS})",
    )
    parser.add_argument(
        "--nanotrack-weights",
        type=Path,
        help="NanoTrack's ONNX folder (default: $SB3_AVT_NANOTRACK, else ../shared/third_party/nanotrack)",
    )
    add_config_arguments(parser, default_preset="paper", resume=False, example="interactions=20000")
    parser.add_argument("--interactions", type=int, help="adversarial learning interactions per seed")
    parser.add_argument("--seeds", type=int, nargs="+", help="one run per seed")
    parser.add_argument(
        "--out", type=output_folder, default=Path("results/adversarial"), help="output folder"
    )
    add_backend_arguments(parser, "seeds (the config's threads each)")
    parser.add_argument(
        "--combine",
        type=Path,
        nargs="+",
        metavar="DIR",
        help="run nothing: put the trackers of these runs (same config and pool) in one plot in --out",
    )
    return parser


def run(parser: argparse.ArgumentParser, args: argparse.Namespace, argv: list[str] | None = None) -> dict:
    """Check the parsed ``args`` (``parser.error`` on a bad one, before any work) and run the stage."""
    import cv2

    cv2.setNumThreads(1)  # a two-stage tracker's OpenCV (NanoTrack's network too): one core per worker
    if args.combine:
        try:
            payload = combine(args.combine, command_line("sb3_avt.adversarial_test", argv))
        except ValueError as e:
            parser.error(str(e))
        args.out.mkdir(parents=True, exist_ok=True)
        AdversarialFile.of(payload).write(args.out / RESULTS)
        print(write_report(args.out, payload))
        return payload
    overrides = list(args.overrides)
    if args.interactions is not None:
        overrides.append(f"interactions={args.interactions}")
    if args.seeds is not None:
        overrides.append(f"seeds={json.dumps(args.seeds)}")
    names = args.trackers or ["meta"]
    config = load_config(parser, AdversarialConfig.from_preset, args.preset, overrides, args.print_config)
    try:
        zoo = open_pool(args.zoo)
        zoo.verify(expect=game_spaces())  # a bad entry fails here, before any episode
        trackers = {}
        for name in names:
            tracker = resolve_tracker(
                name, zoo, gains=args.gains, follow_gains=args.follow_gains, weights=args.nanotrack_weights
            )
            trackers[tracker.label] = tracker
        tasks = RaySeedTasks(zoo.root, args.ray_address) if args.backend == "ray" else None
    except (ValueError, ImportError) as e:  # ZooError is a ValueError
        parser.error(str(e))
    payload = new_payload(command_line("sb3_avt.adversarial_test", argv), str(args.zoo), config)
    run_trackers(trackers, zoo, config, payload, args.out, not args.no_progress, tasks)
    print(write_report(args.out, payload))
    return payload
