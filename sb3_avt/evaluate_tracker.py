"""Evaluate one pool tracker in the columns of the paper's tables (the student, an ablation, a visual RL baseline).

    python -m sb3_avt.evaluate_tracker --zoo zoo/meta --tracker student --out results/student
    python -m sb3_avt.evaluate_tracker --zoo zoo/meta --tracker student --ablation no_attention \\
        --out results/ablations
    python -m sb3_avt.evaluate_tracker --zoo zoo/baselines/sarl --tracker latest --opponents zoo/meta \\
        --out results/visual_rl
    python -m sb3_avt.evaluate_tracker --zoo zoo/meta --tracker meta --tables transfer --out results/transfer

``--tracker`` picks the pool entry: ``meta`` (the fine-tuned meta tracker), ``student`` (the latest
distilled student; ``--ablation no_curriculum`` / ``no_attention`` picks that ablation's run) or
``latest`` (the pool's latest tracker, e.g. a visual RL baseline's pool). It is loaded from its
parameters only (never unpickled) and reads what its observation space says: the grounded state,
or the rendered camera at its own image size. ``--tables`` (default: the tables the paper lists the
method in) gives the columns: ``simple_room`` (Nav-0..4), ``ablation`` (Nav-4, Meta-2), ``transfer``
(Urban City Nav-4, Parking Lot Nav-2). Meta-x teams are drawn uniformly from ``--opponents``
(default: the tracker's pool) every episode. Ten games run side by side; episodes are seeded from
``--seed`` and actions are sampled, as the SPEC evaluates. ``--backend ray`` runs every column as
a Ray task (one CPU each, on this machine or the cluster at ``--ray-address``) with the same
episodes and seeds; this process writes the files as the columns finish.

Writes ``<out>/<method>_<scene>.json`` per scene (rewritten after every setting; a rerun with the
same tracker and rules skips the settings it holds and adds the others, ``--redo`` evaluates all
again; run one process per scene file), with the method the report files the rows under: ``ours``,
``no_curriculum``, ``no_attention``, ``sarl``, ``sarl_plus``, ... taken from the entry's metrics,
or ``--method`` (any other name makes rows of their own). ``--budget LABEL`` files them as the
method trained at a budget other than the paper's: rows of their own in the method's tables, named
with the label (``w/o teacher-student learning, cpu budget (77 min)``), beside the paper's row.
Then ``python -m sb3_avt.report --results results`` lays them beside the paper's figures.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sb3_avt.common.actors import SB3Actor
from sb3_avt.common.cli import add_backend_arguments, add_evaluation_arguments, command_line, positive_int
from sb3_avt.common.config_io import git_revision
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.envs.constants import MAX_STEPS, VISIBILITY_RULES
from sb3_avt.evaluation.paper import PAPER_TABLES, budget_key, method
from sb3_avt.evaluation.ray_tasks import RayColumnTasks
from sb3_avt.evaluation.report import markdown_table
from sb3_avt.evaluation.tables import check_opponents, evaluate_columns, results_path, table_columns
from sb3_avt.evaluation.trackers import (
    STUDENT_ABLATIONS,
    TRACKER_KINDS,
    describe,
    entry_method,
    observation_of,
    tracker_entry,
)
from sb3_avt.pool.shipped import resolve_pool
from sb3_avt.pool.zoo import Zoo, ZooError


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m sb3_avt.evaluate_tracker",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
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
    p.add_argument(
        "--max-steps", type=int, default=MAX_STEPS, help="episode limit (default: 500, the paper's)"
    )
    p.add_argument("--visibility", choices=VISIBILITY_RULES, default="rays", help="the 'in view' rule")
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


def main(argv: list[str] | None = None) -> dict:
    """Parse, pick and load the tracker, evaluate its columns, print the tables; returns the rows."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.max_steps < 1:
        parser.error(f"--max-steps {args.max_steps}: valid: a positive int")
    configure_torch(args.threads)
    try:
        zoo = Zoo.open(resolve_pool(args.zoo))
        zoo.verify()  # a bad entry fails here, before any episode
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
        opponents = Zoo.open(resolve_pool(args.opponents)) if args.opponents else zoo
        if opponents is not zoo:
            opponents.verify()
        check_opponents(opponents, columns)
        policy = zoo.load_policy(entry)
        observation, image_size = observation_of(policy.observation_space)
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
    print(f"{method(key).name}: {header['tracker']} (step {entry.step}), {observation} {image_size}px")
    rows = evaluate_columns(
        SB3Actor(policy, deterministic=args.deterministic),
        columns,
        args.out,
        header,
        opponents=opponents,
        n_episodes=args.episodes,
        seed=args.seed,
        visibility=args.visibility,
        observation=observation,
        image_size=image_size,
        max_steps=args.max_steps,
        progress=not args.no_progress,
        redo=args.redo,
        tasks=tasks,
    )
    for scene, table in rows.items():
        print(f"\n{scene} ({results_path(args.out, key, scene)})\n")
        print(markdown_table(table))
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
