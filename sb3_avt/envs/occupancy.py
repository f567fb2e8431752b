"""Where a scene's walls and box obstacles are: point tests, a world grid and an egocentric grid.

Everything here reads a :class:`~sb3_avt.envs.scenes.SceneSpec` (an episode's, random obstacles
included), not PyBullet: the boxes are axis-aligned and the walls close the rectangle
``[-half_x, half_x] x [-half_y, half_y]``, so a point test is a few comparisons. Players are never in
these maps.

- :func:`blocked`: which points (with a clearance) touch a wall or an obstacle;
- :func:`world_grid`: a grid of the whole scene, for a planner (:mod:`sb3_avt.baselines.planner`);
- :func:`egocentric_grid`: the ``occupancy`` key of the tracker's grounded state
  (``EnvConfig.occupancy_grid``, issue 39), a square around the observer in its own frame;
- :func:`line_of_sight`: whether a segment crosses no obstacle (walls cannot cross the inside).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sb3_avt.envs.constants import OCCUPANCY_SIDE, OCCUPANCY_SUBSAMPLES
from sb3_avt.envs.scenes import SceneSpec


def _box_array(scene: SceneSpec) -> np.ndarray:
    """``(B, 4)``: centre x, centre y, half x, half y of each obstacle."""
    return np.array([(b.x, b.y, b.hx, b.hy) for b in scene.obstacles], dtype=np.float64).reshape(-1, 4)


def blocked(scene: SceneSpec, xy: np.ndarray, clearance: float = 0.0) -> np.ndarray:
    """``(N,)`` bool: whether a disc of radius ``clearance`` at each row of ``xy`` ``(N, 2)`` touches a
    wall (or lies outside them) or an obstacle; the vectorised :meth:`SceneSpec.is_free`, negated."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    out = (np.abs(xy[:, 0]) > scene.half_x - clearance) | (np.abs(xy[:, 1]) > scene.half_y - clearance)
    boxes = _box_array(scene)
    if len(boxes):
        dx = np.abs(xy[:, None, 0] - boxes[None, :, 0]) < boxes[None, :, 2] + clearance
        dy = np.abs(xy[:, None, 1] - boxes[None, :, 1]) < boxes[None, :, 3] + clearance
        out |= (dx & dy).any(axis=1)
    return out


def line_of_sight(scene: SceneSpec, a: np.ndarray, b: np.ndarray, step: float = 0.05) -> bool:
    """Whether the segment from ``a`` to ``b`` (inside the walls) crosses no obstacle, sampled every
    ``step`` metres. Every box counts as high enough to hide a player (a conservative rule: the
    env's visibility rays aim at the legs, the torso and the head)."""
    a, b = np.asarray(a, dtype=np.float64)[:2], np.asarray(b, dtype=np.float64)[:2]
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    points = a + t * (b - a)
    boxes = _box_array(scene)
    if not len(boxes):
        return True
    dx = np.abs(points[:, None, 0] - boxes[None, :, 0]) < boxes[None, :, 2]
    dy = np.abs(points[:, None, 1] - boxes[None, :, 1]) < boxes[None, :, 3]
    return not bool((dx & dy).any())


@dataclass(frozen=True)
class WorldGrid:
    """A grid over a whole scene: ``occupied[i, j]`` for the cell whose centre is
    ``(x0 + (j + 0.5) * resolution, y0 + (i + 0.5) * resolution)`` (rows along y, columns along x).

    Attributes:
        occupied: ``(rows, cols)`` bool, a cell whose centre is within the clearance of a wall or box.
        x0, y0: the grid's lower-left corner (m).
        resolution: a cell's side (m).
    """

    occupied: np.ndarray
    x0: float
    y0: float
    resolution: float

    def cell(self, xy: np.ndarray) -> tuple[int, int]:
        """The ``(row, col)`` of the cell holding point ``xy`` (clipped to the grid)."""
        rows, cols = self.occupied.shape
        j = int(np.clip((xy[0] - self.x0) // self.resolution, 0, cols - 1))
        i = int(np.clip((xy[1] - self.y0) // self.resolution, 0, rows - 1))
        return i, j

    def centre(self, cell: tuple[int, int]) -> np.ndarray:
        """The world point at the centre of ``cell``."""
        i, j = cell
        return np.array([self.x0 + (j + 0.5) * self.resolution, self.y0 + (i + 0.5) * self.resolution])

    def free_at(self, xy: np.ndarray) -> np.ndarray:
        """``(N,)`` bool: whether the cells of the points ``xy`` ``(N, 2)`` are free (outside: not)."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        rows, cols = self.occupied.shape
        j = np.floor((xy[:, 0] - self.x0) / self.resolution).astype(np.int64)
        i = np.floor((xy[:, 1] - self.y0) / self.resolution).astype(np.int64)
        inside = (i >= 0) & (i < rows) & (j >= 0) & (j < cols)
        out = np.zeros(len(xy), dtype=bool)
        out[inside] = ~self.occupied[i[inside], j[inside]]
        return out


def world_grid(scene: SceneSpec, resolution: float = 0.2, clearance: float = 0.0) -> WorldGrid:
    """The :class:`WorldGrid` of ``scene`` at ``resolution`` metres, cells within ``clearance`` of a
    wall or an obstacle occupied (a player's radius plus a margin, for a planner of its centre).

    Raises:
        ValueError: a resolution or clearance out of range.
    """
    if not 0.01 <= resolution <= 2.0:
        raise ValueError(f"resolution={resolution!r} invalid; valid: 0.01..2.0 metres")
    if not clearance >= 0.0:
        raise ValueError(f"clearance={clearance!r} invalid; valid: >= 0 metres")
    cols = int(np.ceil(2.0 * scene.half_x / resolution))
    rows = int(np.ceil(2.0 * scene.half_y / resolution))
    x0, y0 = -cols * resolution / 2.0, -rows * resolution / 2.0
    jj, ii = np.meshgrid(np.arange(cols), np.arange(rows))
    centres = np.stack([x0 + (jj + 0.5) * resolution, y0 + (ii + 0.5) * resolution], axis=-1)
    occupied = blocked(scene, centres.reshape(-1, 2), clearance).reshape(rows, cols)
    return WorldGrid(occupied, x0, y0, resolution)


def egocentric_points(
    cells: int, side: float = OCCUPANCY_SIDE, subsamples: int = OCCUPANCY_SUBSAMPLES
) -> np.ndarray:
    """``(cells, cells, subsamples**2, 2)``: the sample points of each cell of the egocentric grid in
    the observer's frame (``x`` ahead, ``y`` to the left). Cell ``[i, j]`` spans ahead-distance
    ``-side/2 + i * side/cells`` onwards and leftward ``-side/2 + j * side/cells`` onwards: row 0 is
    behind the observer, the last row ahead; column 0 on its right, the last on its left."""
    size = side / cells
    offsets = (np.arange(subsamples) + 0.5) / subsamples * size
    lower = -side / 2.0 + np.arange(cells) * size
    sx = (lower[:, None] + offsets[None, :]).reshape(cells, 1, subsamples, 1)
    sy = (lower[:, None] + offsets[None, :]).reshape(1, cells, 1, subsamples)
    x = np.broadcast_to(sx, (cells, cells, subsamples, subsamples))
    y = np.broadcast_to(sy, (cells, cells, subsamples, subsamples))
    return np.stack([x, y], axis=-1).reshape(cells, cells, subsamples * subsamples, 2)


def egocentric_grid(scene: SceneSpec, pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``(cells, cells)`` float32 in ``0..1``: the fraction of each cell's sample points
    (:func:`egocentric_points`) that a wall or an obstacle covers, around a player at ``pose``
    (``x, y, yaw``) in its own frame; outside the walls counts as covered."""
    x, y, yaw = (float(v) for v in pose[:3])
    c, s = np.cos(yaw), np.sin(yaw)
    local = points.reshape(-1, 2)
    world = np.column_stack([x + c * local[:, 0] - s * local[:, 1], y + s * local[:, 0] + c * local[:, 1]])
    hit = blocked(scene, world).reshape(points.shape[:3])
    return hit.mean(axis=2).astype(np.float32)


__all__ = [
    "WorldGrid",
    "blocked",
    "egocentric_grid",
    "egocentric_points",
    "line_of_sight",
    "world_grid",
]
