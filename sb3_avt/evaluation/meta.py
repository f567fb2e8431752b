"""Evaluating the meta stage: the meta tracker's table and the curriculum of the pool.

- :func:`meta_tracker_table`: the meta tracker in Nav-0..4 and Meta-x (target and distractors
  drawn from the pool per episode), AR / EL / SR with the mislead-lost split and Freq.
- :func:`curriculum`: for pool snapshots at increasing steps, how often the snapshot team's
  distractors enter the view of given trackers and how those trackers' SR changes (the paper's
  "evolution" figure: Freq should rise, and a privileged hand-written follower's SR should fall,
  while the meta tracker holds on); :func:`curriculum_steps` picks the snapshot steps.

Each learned tracker plays the game it was trained on (:func:`view_of`: e.g. the shipped teacher
reads its own motion) unless a ``view`` is given.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from sb3_avt.common.actors import Actor, SB3Actor
from sb3_avt.envs.config import EnvConfig
from sb3_avt.envs.constants import MAX_STEPS
from sb3_avt.envs.observations import TrackerView
from sb3_avt.evaluation.batched import evaluate_batched
from sb3_avt.measure.metrics import summarise
from sb3_avt.pool.zoo import Entry, Zoo, ZooError
from sb3_avt.selfplay.opponents import PoolOpponents, snapshot_team

NAV = ("target", "distractor")


def meta_tracker_entry(zoo: Zoo) -> Entry:
    """The pool's fine-tuned meta tracker, else its latest self-play tracker (never a distilled student)."""
    trackers = [e for e in zoo.entries("tracker") if not e.metrics.get("student")]
    if not trackers:
        raise ZooError(f"pool {zoo.root} has no tracker: run python -m sb3_avt.train_meta first")
    tuned = [e for e in trackers if e.metrics.get("meta_tracker")]
    return (tuned or trackers)[-1]


def sb3_tracker(zoo: Zoo, entry: Entry, deterministic: bool = False) -> SB3Actor:
    """The tracker of ``entry`` as an actor that samples its actions (as the SPEC evaluates), or
    takes the most likely one with ``deterministic``."""
    return SB3Actor(zoo.load_policy(entry), deterministic=deterministic)


def view_of(tracker: Actor) -> TrackerView:
    """What ``tracker`` reads: a learned tracker's view from its observation space
    (:meth:`TrackerView.of`); the grounded state alone for a hand-written one (the follower)."""
    space = getattr(tracker, "observation_space", None)
    return TrackerView.of(space) if space is not None else TrackerView()


def meta_tracker_table(
    tracker: Actor,
    zoo: Zoo,
    n_episodes: int = 100,
    nav: Sequence[int] = (0, 1, 2, 3, 4),
    meta: Sequence[int] = (2,),
    strategy: str = "uniform",
    scene: str = "simple_room",
    seed: int = 0,
    progress: bool = True,
    visibility: str = "rays",
    view: TrackerView | None = None,
    max_steps: int = MAX_STEPS,
    collision: str = "contact",
) -> dict[str, dict[str, Any]]:
    """Summaries of ``tracker`` per setting (``"Nav-0"`` .. ``"Meta-2"``), under the ``visibility``
    and ``collision`` rules.

    ``view`` is what the tracker reads (an image for a visual tracker: the games then render its
    camera; range readings for a meta tracker trained with them; default: :func:`view_of`); Meta-x opponents are drawn from
    ``zoo``; episodes last at most ``max_steps`` (the paper's 500).
    """
    rows: dict[str, dict[str, Any]] = {}
    view = view_of(tracker) if view is None else view
    game = {"visibility": visibility, "max_steps": max_steps, "collision": collision, **view.env_kwargs()}
    for k in nav:
        config = EnvConfig(scene=scene, num_distractors=k, scripted=NAV, **game)
        rows[f"Nav-{k}"] = summarise(
            evaluate_batched(tracker, config, n_episodes, seed=seed, progress=progress, desc=f"Nav-{k}")
        )
    for k in meta:
        config = EnvConfig(scene=scene, num_distractors=k, **game)
        source = PoolOpponents(zoo, strategy)
        records = evaluate_batched(
            tracker, config, n_episodes, opponents=source, seed=seed, progress=progress, desc=f"Meta-{k}"
        )
        rows[f"Meta-{k}"] = summarise(records)
    return rows


def curriculum(
    trackers: Mapping[str, Actor],
    zoo: Zoo,
    steps: Sequence[int],
    n_episodes: int = 50,
    num_distractors: int = 2,
    seed: int = 0,
    progress: bool = True,
    view: TrackerView | None = None,
) -> list[dict[str, Any]]:
    """One row per (snapshot step, tracker): SR, AR, Freq, mislead and lost against that snapshot team.

    ``view``: what every tracker reads (e.g. the meta tracker's range readings; the follower
    ignores them); default: each tracker its own (:func:`view_of`), as it was trained.
    """
    rows = []
    for step in steps:
        team = snapshot_team(zoo, step)
        for name, tracker in trackers.items():
            reads = view_of(tracker) if view is None else view
            config = EnvConfig(num_distractors=num_distractors, **reads.env_kwargs())
            records = evaluate_batched(
                tracker,
                config,
                n_episodes,
                opponents=team,
                seed=seed,
                progress=progress,
                desc=f"step {step} {name}",
            )
            rows.append({"step": step, "tracker": name, **summarise(records)})
    return rows


def curriculum_steps(zoo: Zoo, points: int = 9) -> list[int]:
    """Up to ``points`` snapshot steps with both a target and a distractor, evenly spread over the pool.

    Args:
        zoo: the pool.
        points: how many steps at most (the first and the last always among them).
    """
    if points < 1:
        raise ValueError(f"points={points!r} invalid; valid: a positive int")
    steps = sorted({e.step for e in zoo.entries("target")} & {e.step for e in zoo.entries("distractor")})
    if len(steps) <= points:
        return steps
    picks = np.unique(np.round(np.linspace(0, len(steps) - 1, points)).astype(int))
    return [steps[k] for k in picks]
