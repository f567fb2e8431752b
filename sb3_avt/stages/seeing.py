"""The ``seeing`` stage: does a visual tracker fail at seeing or at steering (issue 38, item 6)?

:func:`make_parser` declares the options, :func:`parse_columns` reads ``SCENE:SETTING`` names and
:func:`run` checks everything before any episode, replays the episodes with
:func:`~sb3_avt.evaluation.seeing.record_seeing` and writes, in ``--out``, one picture per column
(``seeing_<scene>_<setting>.png``), the per-episode scores (``seeing.json``) and their table
(``seeing.md``). ``python -m sb3_avt.seeing`` only parses and calls these.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from sb3_avt.common.actors import SB3Actor
from sb3_avt.common.cli import add_evaluation_arguments, command_line, int_in, stage_parser
from sb3_avt.common.config_io import git_revision, write_atomic, write_file_atomic
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.envs.observations import TrackerView, game_spaces
from sb3_avt.envs.scenes import SCENES
from sb3_avt.evaluation.seeing import load_perception_head, record_seeing
from sb3_avt.evaluation.trackers import tracker_entry
from sb3_avt.measure.runner import Setting
from sb3_avt.pool.shipped import open_pool
from sb3_avt.pool.zoo import Zoo, ZooError
from sb3_avt.reporting.seeing_figure import seeing_figure, seeing_table
from sb3_avt.stages.arguments import add_rules_arguments, rules_of

#: The training room with random textures and light per episode (``augment=True``), as a column's scene.
AUGMENTED = "augmented"
DEFAULT_COLUMNS = ["simple_room:nav-4", f"{AUGMENTED}:nav-4", "urban:nav-4", "parking:nav-2"]


def make_parser(description: str = __doc__) -> argparse.ArgumentParser:
    p = stage_parser("sb3_avt.seeing", description)
    p.add_argument("--zoo", default="zoo/meta", help="the pool holding the student (default: zoo/meta)")
    p.add_argument("--step", type=int, help="the student at this pool step (default: the latest)")
    p.add_argument(
        "--head",
        type=Path,
        help="a perception run's run_dir/perception_head.pt: draw and score its target map (default: the attention)",
    )
    p.add_argument(
        "--columns",
        nargs="+",
        default=DEFAULT_COLUMNS,
        metavar="SCENE:SETTING",
        help=f"scenes ({', '.join(sorted(SCENES))}, or {AUGMENTED}: the training room with random looks "
        f"and light) and settings (default: {' '.join(DEFAULT_COLUMNS)})",
    )
    p.add_argument(
        "--opponents",
        default="zoo/meta",
        help="Meta-x: its latest target and distractor drive them (default: zoo/meta)",
    )
    p.add_argument("--pictures", type=int_in(0, 8), default=3, help="episodes drawn per column (default: 3)")
    add_evaluation_arguments(p, Path("results/seeing"), episodes=20)
    add_rules_arguments(p)
    return p


def latest_team(zoo: Zoo) -> dict[str, SB3Actor]:
    """Meta-x drivers: the pool's latest target and distractor snapshots (sampling, as evaluated).

    Raises:
        ZooError: the pool has no target or no distractor.
    """
    team = {}
    for role in ("target", "distractor"):
        entries = zoo.entries(role)
        if not entries:
            raise ZooError(f"pool {zoo.root.as_posix()} has no {role!r} snapshot for the Meta-x columns")
        team[role] = SB3Actor(zoo.load_policy(entries[-1]))
    return team


def parse_columns(names: list[str]) -> list[tuple[str, str]]:
    """``["urban:nav-4", ...]`` -> ``[("urban", "nav-4"), ...]``.

    Raises:
        ValueError: a name that is not ``scene:setting`` with a known scene and a valid setting.
    """
    columns = []
    valid = sorted(SCENES) + [AUGMENTED]
    for name in names:
        scene, sep, setting = name.partition(":")
        if not sep or scene not in valid:
            raise ValueError(f"--columns {name!r} invalid; valid: SCENE:SETTING with SCENE one of {valid}")
        Setting.parse(setting)  # ValueError naming the setting
        columns.append((scene, setting.lower()))
    return columns


def run(parser: argparse.ArgumentParser, args: argparse.Namespace, argv: list[str] | None = None) -> dict:
    """Check the arguments (``parser.error`` on a bad one, before any episode), replay and write."""
    configure_torch(1)
    try:
        columns = parse_columns(args.columns)
        zoo = open_pool(args.zoo)
        zoo.verify(expect=game_spaces())
        entry = tracker_entry(zoo, "student") if args.step is None else zoo.get("tracker", args.step)
        policy = zoo.load_policy(entry)
        view = TrackerView.of(policy.observation_space)
        if view.observation == "state" or not getattr(policy.lstm_actor, "attention", False):
            raise ValueError(f"{zoo.root.as_posix()}/{entry.file}: not a student with recurrent attention")
        head = None
        if args.head is not None:
            head = load_perception_head(args.head, policy.lstm_actor.conv_lstm_channels)
        teams = (
            latest_team(open_pool(args.opponents))
            if any(Setting.parse(s).kind == "meta" for _, s in columns)
            else None
        )
    except (ValueError, ZooError) as e:
        parser.error(str(e))
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(args.seed, args.seed + args.episodes))
    groups, summaries = [], []
    for scene, setting in columns:
        kwargs = {**view.env_kwargs(), **rules_of(args), "augment": scene == AUGMENTED}
        print(f"{scene} {setting}: {len(seeds)} episodes from seed {args.seed}", flush=True)
        opponents = teams if Setting.parse(setting).kind == "meta" else None
        episodes = record_seeing(
            policy, "simple_room" if scene == AUGMENTED else scene, setting, seeds, kwargs, head, opponents
        )
        name = f"{scene} {setting}"
        groups.append((name, episodes))
        summaries += [{**e.summary(), "column": name} for e in episodes]
        drawn = sorted(episodes, key=lambda e: e.record.failure is None)[: args.pictures]
        if drawn:
            fig = seeing_figure(drawn, f"{name}: {entry.file} ({'perception head' if head else 'attention'})")
            path = out / f"seeing_{scene}_{setting}.png"
            write_file_atomic(path, lambda p, fig=fig: fig.savefig(p, dpi=90, format="png"))
            import matplotlib.pyplot as plt

            plt.close(fig)
        for e in episodes:  # the frames are large: keep only the scores once drawn
            e.frames = e.frames[:0]
    table = seeing_table(groups)
    header = {
        "tracker": f"{zoo.root.as_posix()}/{entry.file}",
        "step": entry.step,
        "head": None if args.head is None else args.head.as_posix(),
        "command": command_line("sb3_avt.seeing", argv),
        "git_revision": git_revision(),
    }
    write_atomic(out / "seeing.json", json.dumps({**header, "episodes": summaries}, indent=1) + "\n")
    write_atomic(out / "seeing.md", f"`{header['command']}`\n\n{table}\n")
    print(table)
    return {"table": table, "episodes": summaries}
