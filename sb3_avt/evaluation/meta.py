"""Evaluating the meta stage: the meta tracker's table and the curriculum of the pool.

- :func:`meta_tracker_table`: the meta tracker in Nav-0..4 and Meta-x (target and distractors
  drawn from the pool per episode), AR / EL / SR with the mislead-lost split and Freq.
- :func:`curriculum`: for pool snapshots at increasing steps, how often the snapshot team's
  distractors enter the view of given trackers and how those trackers' SR changes (the paper's
  "evolution" figure: Freq should rise, and a privileged hand-written follower's SR should fall,
  while the meta tracker holds on).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sb3_avt.common.actors import Actor, SB3Actor  # noqa: E402
from sb3_avt.envs.config import EnvConfig  # noqa: E402
from sb3_avt.envs.constants import MAX_STEPS  # noqa: E402
from sb3_avt.evaluation.batched import evaluate_batched  # noqa: E402
from sb3_avt.measure.metrics import summarise  # noqa: E402
from sb3_avt.pool.zoo import Entry, Zoo, ZooError  # noqa: E402
from sb3_avt.selfplay.opponents import PoolOpponents, snapshot_team  # noqa: E402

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
    observation: str = "state",
    image_size: int = 120,
    max_steps: int = MAX_STEPS,
) -> dict[str, dict[str, Any]]:
    """Summaries of ``tracker`` per setting (``"Nav-0"`` .. ``"Meta-2"``), under the ``visibility`` rule.

    ``observation`` and ``image_size`` are what the tracker reads (``"image"`` or ``"both"`` for a
    visual tracker: the games then render its camera); Meta-x opponents are drawn from ``zoo``;
    episodes last at most ``max_steps`` (the paper's 500).
    """
    rows: dict[str, dict[str, Any]] = {}
    view = {
        "visibility": visibility,
        "observation": observation,
        "image_size": image_size,
        "max_steps": max_steps,
    }
    for k in nav:
        config = EnvConfig(scene=scene, num_distractors=k, scripted=NAV, **view)
        rows[f"Nav-{k}"] = summarise(
            evaluate_batched(tracker, config, n_episodes, seed=seed, progress=progress, desc=f"Nav-{k}")
        )
    for k in meta:
        config = EnvConfig(scene=scene, num_distractors=k, **view)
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
) -> list[dict[str, Any]]:
    """One row per (snapshot step, tracker): SR, AR, Freq, mislead and lost against that snapshot team."""
    rows = []
    for step in steps:
        team = snapshot_team(zoo, step)
        for name, tracker in trackers.items():
            config = EnvConfig(num_distractors=num_distractors)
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


def plot_curriculum(rows: Sequence[Mapping[str, Any]], title: str = "Curriculum of the pool") -> plt.Figure:
    """Freq and SR against the snapshot step, one line per tracker."""
    fig, (ax_f, ax_s) = plt.subplots(1, 2, figsize=(10, 4))
    for name in dict.fromkeys(r["tracker"] for r in rows):
        mine = [r for r in rows if r["tracker"] == name]
        x = [r["step"] / 1e6 for r in mine]
        ax_f.plot(x, [r["Freq"] for r in mine], marker="o", label=name)
        ax_s.errorbar(
            x,
            [r["SR"] for r in mine],
            yerr=[r.get("SR_se") or 0.0 for r in mine],
            marker="o",
            capsize=3,
            label=name,
        )
    ax_f.set_xlabel("pool snapshot (M interactions)")
    ax_f.set_ylabel("distractors in view per step")
    ax_s.set_xlabel("pool snapshot (M interactions)")
    ax_s.set_ylabel("success rate")
    ax_s.set_ylim(-0.05, 1.05)
    for ax in (ax_f, ax_s):
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(title)
    fig.tight_layout()
    return fig
