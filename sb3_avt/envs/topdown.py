"""Top-down pictures of an episode: the scene, the players' paths and the tracker's view cone."""

from __future__ import annotations

import math
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Rectangle, Wedge  # noqa: E402

from sb3_avt.envs.constants import FOV_DEG, PLAYER_RADIUS, VIEW_RANGE  # noqa: E402
from sb3_avt.envs.scenes import SceneSpec  # noqa: E402

_COLOURS = {"tracker": "tab:blue", "target": "tab:red", "distractor": "tab:orange"}


def plot_episode(
    scene: SceneSpec,
    trajectory: np.ndarray,
    names: Sequence[str],
    cone_every: int = 100,
    title: str | None = None,
    ax: plt.Axes | None = None,
) -> plt.Figure:
    """Draw an episode seen from above.

    Args:
        scene: the layout (walls and obstacles are drawn).
        trajectory: ``(T, N, 3)`` world poses ``(x, y, yaw)`` per step and player, tracker first.
        names: agent names of the ``N`` players.
        cone_every: draw the tracker's 90-degree, 7 m view cone every this many steps (and at the end).
        title: figure title.
        ax: axes to draw into (a new figure if ``None``).
    """
    trajectory = np.asarray(trajectory)
    if trajectory.ndim != 3 or trajectory.shape[1] != len(names) or trajectory.shape[2] != 3:
        raise ValueError(f"trajectory must be (T, {len(names)}, 3), got {trajectory.shape}")
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 6 * scene.half_y / scene.half_x + 0.4))
    else:
        fig = ax.figure
    room = Rectangle((-scene.half_x, -scene.half_y), 2 * scene.half_x, 2 * scene.half_y, fill=False, lw=2)
    ax.add_patch(room)
    for b in scene.obstacles:
        ax.add_patch(Rectangle((b.x - b.hx, b.y - b.hy), 2 * b.hx, 2 * b.hy, color="0.55"))
    steps = list(range(0, len(trajectory), max(1, cone_every)))
    if steps[-1] != len(trajectory) - 1:
        steps.append(len(trajectory) - 1)
    for t in steps:
        x, y, yaw = trajectory[t, 0]
        alpha = 0.08 if t != steps[-1] else 0.25
        cone = Wedge(
            (x, y),
            VIEW_RANGE,
            math.degrees(yaw) - FOV_DEG / 2,
            math.degrees(yaw) + FOV_DEG / 2,
            color="tab:blue",
            alpha=alpha,
            lw=0,
        )
        ax.add_patch(cone)
        cone.set_clip_path(room)
    for k, name in enumerate(names):
        colour = _COLOURS["distractor" if name.startswith("distractor") else name]
        path = trajectory[:, k, :2]
        label = name if k < 2 else ("distractors" if k == 2 else None)
        ax.plot(path[:, 0], path[:, 1], color=colour, lw=2.0 if k == 0 else 1.0, alpha=0.8, label=label)
        x, y, yaw = trajectory[-1, k]
        ax.add_patch(Circle((x, y), PLAYER_RADIUS, color=colour))
        ax.arrow(x, y, 0.5 * math.cos(yaw), 0.5 * math.sin(yaw), width=0.04, color=colour)
    ax.set_xlim(-scene.half_x - 0.5, scene.half_x + 0.5)
    ax.set_ylim(-scene.half_y - 0.5, scene.half_y + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or f"{scene.name}: {len(trajectory) - 1} steps")
    fig.tight_layout()
    return fig
