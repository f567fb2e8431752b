"""The ``evaluate`` stage: one tracker in chosen settings (``python -m sb3_avt.evaluate``).

:func:`make_parser` declares its options (``description`` is the entry point's docstring), :func:`build_tracker`
turns the parsed tracker options into a :class:`~sb3_avt.evaluation.trackers.ResolvedTracker` and its
actor, and :func:`run` evaluates each setting, prints the table, and saves the JSON after every
setting (and the failure videos with ``--videos``). The entry point only parses and calls these.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from sb3_avt.common.cli import (
    add_evaluation_arguments,
    command_line,
    int_in,
    output_file,
    positive_int,
    stage_parser,
)
from sb3_avt.common.config_io import git_revision
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.envs.config import AUGMENT_LOOKS, MAX_IMAGE_SIZE, OBSERVATIONS, RENDERERS, EnvConfig
from sb3_avt.envs.constants import MAX_RANDOM_OBSTACLES, MIN_IMAGE_SIZE
from sb3_avt.envs.observations import game_spaces
from sb3_avt.envs.scenes import SCENES
from sb3_avt.evaluation.trackers import (
    ALGORITHMS,
    STUDENT_ABLATIONS,
    TRACKER_KINDS,
    ResolvedTracker,
    resolve_tracker,
)
from sb3_avt.evaluation.videos import add_video_arguments, write_failure_videos
from sb3_avt.measure.results import update_results
from sb3_avt.measure.runner import EvaluationResult, Setting, evaluate_settings
from sb3_avt.pool.shipped import open_pool
from sb3_avt.reporting.tables import print_table
from sb3_avt.stages.arguments import add_rules_arguments, rules_of

TRACKERS = ("follower", "planner", "random")
DEFAULT_SETTINGS = ("nav-0", "nav-1", "nav-2", "nav-3", "nav-4")


def make_parser(description: str = __doc__) -> argparse.ArgumentParser:
    """The ``evaluate`` stage's options, with ``description`` as the ``--help`` text."""
    p = stage_parser("sb3_avt.evaluate", description)
    who = p.add_mutually_exclusive_group()
    who.add_argument(
        "--tracker", choices=TRACKERS, default="follower", help="built-in tracker (default: follower)"
    )
    who.add_argument(
        "--model",
        type=Path,
        help="an SB3 .zip (model.save); read from plain data and tensors only, never unpickled",
    )
    who.add_argument(
        "--zoo",
        type=Path,
        help="a pool folder: evaluate one of its trackers (--pool-tracker), loaded from parameters only",
    )
    p.add_argument(
        "--pool-tracker",
        choices=TRACKER_KINDS,
        default="meta",
        help="with --zoo: meta (default), student (--ablation picks an ablation's) or latest",
    )
    p.add_argument("--ablation", action="append", choices=STUDENT_ABLATIONS, default=[], help="with --zoo")
    p.add_argument(
        "--algo",
        choices=list(ALGORITHMS),
        default="auto",
        help="class of --model; auto reads it from its policy",
    )
    p.add_argument(
        "--deterministic", action="store_true", help="--model or --zoo takes its most likely action"
    )
    p.add_argument(
        "--settings", nargs="+", default=list(DEFAULT_SETTINGS), help="e.g. nav-0 nav-2 (default: nav-0..4)"
    )
    add_evaluation_arguments(p, None, out_help="write the results as JSON here", out_type=output_file)
    p.add_argument("--scene", choices=sorted(SCENES), default="simple_room")
    p.add_argument(
        "--observation", choices=OBSERVATIONS, help="tracker input (default: state, or the model's)"
    )
    p.add_argument(
        "--image-size",
        type=int_in(MIN_IMAGE_SIZE, MAX_IMAGE_SIZE),
        help="image side (default: the model's, else 120, the paper's)",
    )
    p.add_argument("--augment", action="store_true", help="randomise textures and light per episode")
    p.add_argument(
        "--augment-looks",
        choices=AUGMENT_LOOKS,
        default="scene",
        help="with --augment: the room's own textures (scene) or the wide random-palette families (wide)",
    )
    p.add_argument(
        "--random-obstacles",
        type=int_in(0, MAX_RANDOM_OBSTACLES),
        default=0,
        help="boxes of random size and place added to the scene every episode (default 0: none)",
    )
    p.add_argument("--renderer", choices=RENDERERS, default="auto")
    add_rules_arguments(p)
    p.add_argument("--threads", type=positive_int, default=1, help="torch threads for --model")
    p.add_argument(
        "--method",
        help="the method key the report files the rows under (default: from the pool entry), e.g. "
        "an ablation that is not one of the paper's",
    )
    add_video_arguments(p)
    return p


def build_tracker(args: argparse.Namespace) -> tuple[ResolvedTracker, Any]:
    """The tracker of the parsed arguments (:func:`~sb3_avt.evaluation.trackers.resolve_tracker`)
    and its actor for ``args.seed``.

    Raises:
        ValueError: a missing ``--model`` file, a bad pool (``ZooError``), an ``--algo`` that does
            not fit the file.
    """
    zoo = None
    if args.zoo is not None:
        configure_torch(args.threads)
        zoo = open_pool(args.zoo)
        zoo.verify(expect=game_spaces())  # a bad entry fails here, before any episode
        name = args.pool_tracker
    elif args.model is not None:
        configure_torch(args.threads)
        if not args.model.is_file():
            raise ValueError(f"--model {args.model}: no such file")
        name = str(args.model)
    else:
        name = args.tracker
    t = resolve_tracker(name, zoo, ablations=args.ablation, deterministic=args.deterministic, algo=args.algo)
    return t, t.make(args.seed)


def run(
    parser: argparse.ArgumentParser, args: argparse.Namespace, argv: list[str] | None = None
) -> dict[str, EvaluationResult]:
    """Check the parsed ``args`` (``parser.error`` on a bad one, before any episode), build the
    tracker, evaluate each setting, print the table and save the JSON; returns the results."""
    try:
        settings = [Setting.parse(s) for s in args.settings]
    except ValueError as e:
        parser.error(str(e))
    meta = [s.name for s in settings if s.kind == "meta"]
    if meta:
        parser.error(
            f"settings {meta} need opponent policies, which this entry point does not load; use "
            "sb3_avt.measure.runner.evaluate(..., opponents=...) or python -m sb3_avt.evaluate_meta"
        )
    try:
        resolved, tracker = build_tracker(args)
    except ValueError as e:
        parser.error(str(e))
    name, needed, size, method = (
        resolved.description,
        resolved.view.observation,
        resolved.view.image_size,
        args.method or resolved.method,
    )
    observation = args.observation or needed
    privileged = args.tracker in ("follower", "planner")
    if privileged and args.model is None and args.zoo is None and observation == "image":
        parser.error(f"the {args.tracker} reads the grounded state: use --observation state or both")
    env_kwargs = {
        "scene": args.scene,
        "observation": observation,
        "image_size": args.image_size or size,
        "augment": args.augment,
        "augment_looks": args.augment_looks,
        "renderer": args.renderer,
        **rules_of(args),
        **({"random_obstacles": args.random_obstacles} if args.random_obstacles else {}),
        # a tracker that reads range readings or its motion gets them (absent otherwise: files as before)
        **resolved.view.readings(),
    }
    try:
        EnvConfig(**env_kwargs)  # e.g. a model's image size the env cannot render: refused before any episode
    except ValueError as e:
        parser.error(str(e))
    metadata = {
        "command": command_line("sb3_avt.evaluate", argv),
        "git_revision": git_revision(),
        "tracker": name,
        **({"method": method} if method else {}),  # a pool's student is not its teacher
        "episodes": args.episodes,
        "seed": args.seed,
        "env_kwargs": env_kwargs,
        "deterministic": args.deterministic,
    }
    results: dict[str, EvaluationResult] = {}

    def save(result: EvaluationResult) -> None:
        results[result.setting] = result
        if args.out is not None:  # after every setting, so a long run keeps what it finished
            update_results(results, args.out, metadata)  # under a lock: another run's settings stay
        if args.videos is not None:
            entries = write_failure_videos(
                tracker, result, args.videos, args.videos_per_kind, None, env_kwargs, args.deterministic
            )
            print(f"{result.setting}: {len(entries)} failure videos in {args.videos}")

    evaluate_settings(
        tracker,
        settings,
        on_result=save,
        n_episodes=args.episodes,
        seed=args.seed,
        env_kwargs=env_kwargs,
        deterministic=args.deterministic,
        progress=not args.no_progress,
    )
    print_table(results, title=f"{name}, {args.scene}, {args.episodes} episodes, seed {args.seed}")
    if args.out is not None:
        print(f"results written to {args.out}")
    return results
