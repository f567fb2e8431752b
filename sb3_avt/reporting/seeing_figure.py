"""Pictures of what a visual tracker looked at (issue 38, item 6), from :mod:`sb3_avt.evaluation.seeing`.

:func:`seeing_figure`: one row per episode. The first columns are frames at chosen steps, each with
the true target outlined in red, distractors in orange, the tracker's map as a heat overlay and its
peak cell boxed (white on the target, black elsewhere). The last column is the episode over time:
target in view, the map's peak on the target, on a distractor. :func:`seeing_table` is the
per-scene markdown table of the same scores.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from sb3_avt.envs.labels import DISTRACTOR, TARGET
from sb3_avt.evaluation.seeing import SEEING_BAR, SeenEpisode


def snapshot_steps(episode: SeenEpisode, count: int = 4) -> list[int]:
    """``count`` steps to draw: spread over the episode, the last one the step before the target was
    last seen when the episode failed (the moment it lost it)."""
    T = len(episode.frames)
    last = T - 1
    if episode.record.failure is not None and episode.in_view.any():
        last = int(np.flatnonzero(episode.in_view)[-1])
    steps = sorted(set(np.linspace(0, last, count).round().astype(int).tolist()))
    return steps


def _draw_frame(ax: Any, episode: SeenEpisode, t: int) -> None:
    from matplotlib import patches

    frame, labels, score = episode.frames[t], episode.labels[t], episode.map[t]
    h, w = labels.shape
    side = score.shape[-1]
    ax.imshow(frame)
    ax.imshow(
        np.kron(score, np.ones((h // side + 1, w // side + 1)))[:h, :w],
        cmap="viridis",
        alpha=0.45,
        extent=(-0.5, w - 0.5, h - 0.5, -0.5),
    )
    for cls, colour in ((TARGET, "red"), (DISTRACTOR, "orange")):
        if (labels == cls).any():
            ax.contour(labels == cls, levels=[0.5], colors=colour, linewidths=1.0)
    row, col = np.unravel_index(int(np.argmax(score)), score.shape)
    cell_h, cell_w = h / side, w / side
    colour = "white" if episode.peak_on_target[t] else "black"
    ax.add_patch(
        patches.Rectangle(
            (col * cell_w - 0.5, row * cell_h - 0.5), cell_w, cell_h, fill=False, ec=colour, lw=1.5
        )
    )
    ax.set_title(f"step {t}", fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])


def _draw_timeline(ax: Any, episode: SeenEpisode) -> None:
    t = np.arange(len(episode.frames))
    for k, (name, values, colour) in enumerate(
        (
            ("target in view", episode.in_view, "tab:green"),
            ("peak on target", episode.peak_on_target & episode.in_view, "tab:blue"),
            ("peak on distractor", episode.peak_on_distractor, "tab:orange"),
        )
    ):
        ax.fill_between(t, k, k + 0.8 * values, step="post", color=colour, lw=0, label=name)
    ax.set_yticks([0.4, 1.4, 2.4], ["in view", "on target", "on distractor"], fontsize=7)
    ax.set_xlim(0, max(1, len(t) - 1))
    ax.set_xlabel("step", fontsize=8)
    s = episode.summary()
    ax.set_title(
        f"{s['verdict']}: EL {s['length']}, peak on target {s['seeing_share']:.2f} of in-view steps",
        fontsize=8,
    )


def seeing_figure(episodes: Sequence[SeenEpisode], title: str, snapshots: int = 4) -> Any:
    """The figure described in the module docstring (a ``matplotlib`` Figure; the caller saves and closes it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not episodes:
        raise ValueError("no episodes to draw")
    rows = len(episodes)
    fig = plt.figure(figsize=(2.0 * snapshots + 4.5, 2.3 * rows + 0.6))
    grid = fig.add_gridspec(rows, snapshots + 1, width_ratios=[1] * snapshots + [2.2])
    for r, episode in enumerate(episodes):
        steps = snapshot_steps(episode, snapshots)
        for c, t in enumerate(steps):
            _draw_frame(fig.add_subplot(grid[r, c]), episode, t)
        ax = fig.add_subplot(grid[r, snapshots])
        _draw_timeline(ax, episode)
        fig.text(
            0.005,
            1 - (r + 0.5) / rows * (1 - 0.6 / (2.3 * rows + 0.6)),
            f"seed {episode.seed}",
            rotation=90,
            fontsize=8,
            va="center",
        )
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0.015, 0, 1, 1))
    return fig


def seeing_table(groups: Sequence[tuple[str, Sequence[SeenEpisode]]]) -> str:
    """Markdown: per group (a scene and setting), episodes, SR, the target's in-view share, the
    peak-on-target share of in-view steps, and the failures split into seeing and steering."""
    lines = [
        "| scene, setting | episodes | SR | target in view | peak on target (in view) | peak on a distractor (in view) | failures: seeing / steering |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, episodes in groups:
        sums = [e.summary() for e in episodes]
        n = len(sums)
        sr = sum(s["verdict"] == "success" for s in sums) / max(1, n)
        in_view = np.concatenate([e.in_view for e in episodes]) if episodes else np.zeros(0, bool)
        on_target = (
            np.concatenate([e.peak_on_target[e.in_view] for e in episodes]) if episodes else np.zeros(0)
        )
        on_distractor = (
            np.concatenate([e.peak_on_distractor[e.in_view] for e in episodes]) if episodes else np.zeros(0)
        )
        seeing = sum(s["verdict"] == "seeing" for s in sums)
        steering = sum(s["verdict"] == "steering" for s in sums)
        lines.append(
            f"| {name} | {n} | {sr:.2f} | {in_view.mean() if in_view.size else float('nan'):.2f} "
            f"| {on_target.mean() if on_target.size else float('nan'):.2f} "
            f"| {on_distractor.mean() if on_distractor.size else float('nan'):.2f} | {seeing} / {steering} |"
        )
    lines.append("")
    lines.append(
        f"A failure is *seeing* when the map peaked on the target in under {SEEING_BAR:.0%} of the steps "
        "the target was in view, else *steering*."
    )
    return "\n".join(lines)
