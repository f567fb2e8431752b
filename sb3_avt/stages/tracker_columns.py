"""The ``evaluate_tracker`` stage: a pool tracker's rows in the columns of the paper's tables.

:func:`make_parser` declares its options (``description``: the entry point's docstring, which
explains them), :func:`pick_columns` narrows the tables' columns, and :func:`run` checks the
arguments, loads the tracker from its pool, evaluates its columns here or as Ray tasks, and prints
the tables. ``python -m sb3_avt.evaluate_tracker`` only parses and calls these.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sb3_avt.common.actors import SB3Actor
from sb3_avt.common.cli import (
    add_backend_arguments,
    add_evaluation_arguments,
    command_line,
    positive_int,
    stage_parser,
)
from sb3_avt.common.config_io import git_revision
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.envs.observations import TrackerView, game_spaces
from sb3_avt.evaluation.columns import check_opponents, evaluate_columns, results_path, table_columns
from sb3_avt.evaluation.paper import PAPER_TABLES, budget_key, method
from sb3_avt.evaluation.ray_tasks import RayColumnTasks
from sb3_avt.evaluation.trackers import (
    STUDENT_ABLATIONS,
    TRACKER_KINDS,
    describe,
    entry_method,
    tracker_entry,
)
from sb3_avt.pool.shipped import open_pool
from sb3_avt.pool.zoo import ZooError
from sb3_avt.reporting.tables import summary_markdown
from sb3_avt.stages.arguments import add_rules_arguments, rules_of


def make_parser(description: str = __doc__) -> argparse.ArgumentParser:
    """The ``evaluate_tracker`` stage's options, with ``description`` as the ``--help`` text."""
    p = stage_parser("sb3_avt.evaluate_tracker", description)
    p.add_argument("--zoo", default="zoo/meta", help="the pool holding the tracker (default: zoo/meta)")
    p.add_argument(
        "--tracker", choices=TRACKER_KINDS, default="student", help="which entry (default: student)"
    )
    p.add_argument(
        "--step",
        type=int,
        help="the tracker entry at this pool step instead of the kind's latest (e.g. one of two students)",
    )
    p.add_argument(
        "--ablation",
        action="append",
        choices=STUDENT_ABLATIONS,
        default=[],
        help="the student of that ablation",
    )
    p.add_argument("--opponents", help="pool of the Meta-x teams (default: --zoo)")
    p.add_argument(
        "--tables", nargs="+", choices=sorted(PAPER_TABLES), help="paper tables whose columns to run"
    )
    p.add_argument(
        "--columns",
        nargs="+",
        metavar="SCENE:SETTING",
        help="only these columns of the tables (e.g. simple_room:nav-3 urban:nav-4), to split a "
        "method's columns between processes writing different --out folders",
    )
    p.add_argument("--method", help="the method key the rows are filed under (default: from the entry)")
    p.add_argument(
        "--budget",
        help="the budget it was trained at, when not the paper's (e.g. 'cpu budget (77 min)'): its rows "
        "are the method's, labelled with it, and never stand in for the paper's row",
    )
    add_evaluation_arguments(p, Path("results/student"))
    add_rules_arguments(p)
    p.add_argument("--deterministic", action="store_true", help="take the most likely action")
    p.add_argument(
        "--redo", action="store_true", help="evaluate again the settings the output files already hold"
    )
    add_backend_arguments(p, "columns (a CPU each)")
    p.add_argument("--threads", type=positive_int, default=1, help="torch threads")
    return p


def pick_columns(columns: list[tuple[str, str]], wanted: list[str]) -> list[tuple[str, str]]:
    """The ``(scene, setting)`` columns named ``scene:setting`` in ``wanted``, in the tables' order.

    Raises:
        ValueError: a name that is not one of ``columns``.
    """
    valid = [f"{scene}:{setting}" for scene, setting in columns]
    bad = [w for w in wanted if w not in valid]
    if bad:
        raise ValueError(f"--columns {bad[0]!r} is not a column of these tables; valid: {valid}")
    return [c for c, name in zip(columns, valid, strict=True) if name in wanted]


def run(parser: argparse.ArgumentParser, args: argparse.Namespace, argv: list[str] | None = None) -> dict:
    """Check the parsed ``args`` (``parser.error`` on a bad one, before any episode), load the
    tracker, evaluate its columns, print the tables; returns the rows."""
    configure_torch(args.threads)
    try:
        zoo = open_pool(args.zoo)
        zoo.verify(expect=game_spaces())  # a bad entry fails here, before any episode
        entry = tracker_entry(zoo, args.tracker, args.ablation)
        if args.step is not None:
            entry = zoo.get("tracker", args.step)
            if args.tracker == "student" and not entry.metrics.get("student"):
                raise ValueError(
                    f"--step {args.step}: the tracker there is not a student; drop --step or pick a student's step"
                )
        key = args.method or entry_method(entry)
        if args.budget is not None:
            key = budget_key(key, args.budget)
        tables = args.tables or list(method(key).expected) or ["simple_room"]
        columns = table_columns(tables)
        if args.columns:
            columns = pick_columns(columns, args.columns)
        opponents = open_pool(args.opponents) if args.opponents else zoo
        if opponents is not zoo:
            opponents.verify(expect=game_spaces())
        check_opponents(opponents, columns)
        policy = zoo.load_policy(entry)
        view = TrackerView.of(policy.observation_space)
        tasks = None
        if args.backend == "ray":
            tasks = RayColumnTasks(zoo.root, entry.step, args.deterministic, opponents.root, args.ray_address)
    except (ValueError, ZooError, ImportError) as e:
        parser.error(str(e))
    command = command_line("sb3_avt.evaluate_tracker", argv)
    header = {
        "method": key,
        **describe(zoo, entry),
        "opponents": opponents.root.as_posix(),
        "deterministic": args.deterministic,
        "command": command,
        "git_revision": git_revision(),
    }
    print(
        f"{method(key).name}: {header['tracker']} (step {entry.step}), {view.observation} {view.image_size}px"
    )
    rows = evaluate_columns(
        SB3Actor(policy, deterministic=args.deterministic),
        columns,
        args.out,
        header,
        opponents=opponents,
        n_episodes=args.episodes,
        seed=args.seed,
        view=view,
        **rules_of(args),
        progress=not args.no_progress,
        redo=args.redo,
        tasks=tasks,
    )
    for scene, table in rows.items():
        print(f"\n{scene} ({results_path(args.out, key, scene)})\n")
        print(summary_markdown(table))
    return rows
