"""A privileged planner: the hand-written follower, with path planning around walls and obstacles.

Like :class:`~sb3_avt.baselines.follower.PrivilegedFollower` it is a reference, not a learned policy,
and it cheats more: it is handed the env at every reset (the evaluation runner's
``observe_reset(env)``) and reads from it the episode's map (the scene's boxes and walls with the
random obstacles, :func:`sb3_avt.envs.occupancy.world_grid`) and the players' world poses. Each step

1. the follower scores the 7 actions by its lookahead on the grounded state
   (:meth:`PrivilegedFollower.scores`; with ``true_motion`` told the tracker's true motion of its
   last step instead of dead-reckoning it); each lookahead path, put into the world, costs
   ``collision_penalty`` a step for every step in a cell within ``clearance`` of a wall or an
   obstacle (the follower alone cannot see them: it walks into boxes);
2. while the target is in the line of sight (no box between them), that is the whole score;
3. when a box hides the target, it plans: every ``replan_every`` steps it picks a goal, the nearest
   of the points ``standoff_radii`` from the target (``standoff_angles`` around it) that is free and
   sees the target, finds an A* path there on the grid (8-connected, ``resolution`` metres, corners
   not cut), and scores the actions by how near their lookahead comes to the farthest point of the
   path it can walk to straight, within ``lookahead_distance``, pushed out to that distance in its
   direction, and by how far their headings turn from the target (plus the collision cost).

Deterministic: the same episode gives the same actions. It drives the tracker of one game at a time.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sb3_avt.baselines.follower import FollowerConfig, PrivilegedFollower
from sb3_avt.envs.constants import PLAYER_RADIUS, RHO_STAR
from sb3_avt.envs.occupancy import WorldGrid, line_of_sight, world_grid

_SQRT2 = math.sqrt(2.0)
_NEIGHBOURS = ((-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0)) + tuple(
    (di, dj, _SQRT2) for di in (-1, 1) for dj in (-1, 1)
)


@dataclass(frozen=True)
class PlannerConfig:
    """Settings of :class:`PrivilegedPlanner` (metres, steps).

    Attributes:
        resolution: side of a grid cell.
        clearance: a cell within this distance of a wall or obstacle is occupied (a player's
            radius 0.25 plus a margin).
        replan_every: steps between two plans while the target is hidden.
        lookahead_distance: the farthest point of the path steered at.
        standoff_radii: distances from the target of the candidate goals (the reward's is 2.5).
        standoff_angles: candidate goals per radius, evenly around the target.
        collision_penalty: score added per lookahead step in an occupied cell.
        discount: weight decay per lookahead step of the path-following score.
        facing_weight: weight of the lookahead's heading away from the hidden target (0 facing it,
            1 away) in the path-following score, so that it faces the target when it sees it again.
        plan_after: plan only once the target has been out of view this many steps (0: as soon
            as a box is between them).
        true_motion: tell the follower the tracker's true motion of its last step (read from the
            env) instead of letting it dead-reckon.
        follower: the follower's own settings.
    """

    resolution: float = 0.2
    clearance: float = PLAYER_RADIUS + 0.1
    replan_every: int = 5
    lookahead_distance: float = 1.5
    standoff_radii: tuple[float, ...] = (2.0, RHO_STAR, 3.0)
    standoff_angles: int = 16
    collision_penalty: float = 2.0
    discount: float = 0.95
    facing_weight: float = 0.0
    true_motion: bool = False
    plan_after: int = 0
    follower: FollowerConfig = FollowerConfig()

    def __post_init__(self) -> None:
        if not 0.05 <= self.resolution <= 1.0:
            raise ValueError(f"resolution={self.resolution!r} invalid; valid: 0.05..1.0 metres")
        if not self.clearance >= 0.0:
            raise ValueError(f"clearance={self.clearance!r} invalid; valid: >= 0 metres")
        if self.replan_every < 1:
            raise ValueError(f"replan_every={self.replan_every!r} invalid; valid: a positive int")
        if not self.standoff_radii or min(self.standoff_radii) <= 0.0:
            raise ValueError(f"standoff_radii={self.standoff_radii!r} invalid; valid: positive distances")
        if self.standoff_angles < 1:
            raise ValueError(f"standoff_angles={self.standoff_angles!r} invalid; valid: a positive int")


def astar(
    occupied: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
) -> list[tuple[int, int]] | None:
    """The shortest 8-connected path of free cells from ``start`` to ``goal`` on ``occupied``
    (``(rows, cols)`` bool), both ends included, or ``None`` when there is none. A diagonal step
    needs both cells beside it free (no corner is cut); ``start`` may itself be occupied (a tracker
    pressed against a box still plans its way out)."""
    rows, cols = occupied.shape
    if occupied[goal]:
        return None
    gi, gj = goal

    def h(i: int, j: int) -> float:
        di, dj = abs(i - gi), abs(j - gj)
        return max(di, dj) + (_SQRT2 - 1.0) * min(di, dj)

    cost = {start: 0.0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    frontier = [(h(*start), 0.0, start)]
    closed: set[tuple[int, int]] = set()
    while frontier:
        _, g, node = heapq.heappop(frontier)
        if node in closed:
            continue
        if node == goal:
            path = [node]
            while node in parent:
                node = parent[node]
                path.append(node)
            return path[::-1]
        closed.add(node)
        i, j = node
        for di, dj, step in _NEIGHBOURS:
            ni, nj = i + di, j + dj
            if not (0 <= ni < rows and 0 <= nj < cols) or occupied[ni, nj]:
                continue
            if di and dj and (occupied[i + di, j] or occupied[i, j + dj]):
                continue
            new = g + step
            if new < cost.get((ni, nj), math.inf):
                cost[(ni, nj)] = new
                parent[(ni, nj)] = node
                heapq.heappush(frontier, (new + h(ni, nj), new, (ni, nj)))
    return None


def _segment_free(grid: WorldGrid, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether every grid cell the segment ``a``-``b`` passes (sampled at half a cell) is free once
    it has left the occupied cells it may start in (a tracker may stand closer to a box than the
    clearance, and must still be able to steer away from it)."""
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / (0.5 * grid.resolution))) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    free = grid.free_at(a + t * (b - a))
    first = int(np.argmax(free)) if free.any() else n
    return bool(free[first:].all()) and first < n


class PrivilegedPlanner:
    """An :class:`~sb3_avt.common.actors.Actor` that follows the target around walls and obstacles.

    Reads the grounded state (``"state"`` or ``"both"`` observation) and, through
    :meth:`observe_reset`, the env itself (map and world poses). See the module docstring.

    Args:
        config: planning and lookahead settings.
    """

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config or PlannerConfig()
        self.follower = PrivilegedFollower(self.config.follower)
        self._env: Any = None
        self._grid: WorldGrid | None = None
        self._path: list[np.ndarray] = []
        self._since_plan = 0
        self.planned_steps = 0  # steps of the last episodes steered along a path (a diagnostic)

    def reset(self, agents: Sequence[str] | None = None) -> None:
        """Forget the episode (the env stays until the next :meth:`observe_reset`)."""
        self.follower.reset(agents)
        self._path = []
        self._since_plan = 0

    def forget(self, agents: Sequence[str]) -> None:
        """Drop the memory of agents that left."""
        self.reset(agents)

    def observe_reset(self, env: Any) -> None:
        """Take the map of the episode ``env`` has just reset (its ``scene``, random obstacles
        included) and keep ``env`` to read the players' world poses from."""
        cfg = self.config
        self._env = env
        self._grid = world_grid(env.scene, cfg.resolution, cfg.clearance)
        self._path = []
        self._since_plan = 0

    def act(self, observations: Mapping[str, Any]) -> dict[str, int]:
        """One action per agent (one game's tracker) from its grounded-state observation."""
        if len(observations) > 1:
            raise ValueError(
                f"PrivilegedPlanner drives one game's tracker, got {len(observations)} agents; "
                "use one planner per game"
            )
        return {agent: self._act(agent, obs) for agent, obs in observations.items()}

    def __call__(self, observation: Mapping[str, Any]) -> int:
        return self._act("tracker", observation)

    def _act(self, agent: str, obs: Mapping[str, Any]) -> int:
        if self._env is None or self._grid is None:
            raise RuntimeError(
                "PrivilegedPlanner has no map: call observe_reset(env) after each reset "
                "(sb3_avt.measure.runner.evaluate does)"
            )
        cfg = self.config
        motion = None
        if cfg.true_motion:
            motion = self._env.velocities[0].copy()
            if self._env.collided[0]:
                motion[0] = 0.0  # the contact kept it in place
        scores, path, yaw = self.follower.scores(agent, obs, motion)
        poses = self._env.world_poses()
        me, target = poses[0], poses[1, :2]
        world_path = self._to_world(me, path)
        discounts = cfg.discount ** np.arange(path.shape[1])
        collisions = ~self._grid.free_at(world_path.reshape(-1, 2)).reshape(path.shape[:2])
        scores = scores + cfg.collision_penalty * (collisions @ discounts)
        unseen = int(self._env.tracker_status()["lost_steps"])
        if unseen < cfg.plan_after or line_of_sight(self._env.scene, me[:2], target):
            self._path = []
            self._since_plan = 0
        else:
            self.planned_steps += 1
            waypoint = self._waypoint(me[:2], target)
            if waypoint is not None:
                gap = np.linalg.norm(world_path - waypoint, axis=-1)  # (A, H)
                # Keep turning towards the hidden target, to face it when it comes into sight.
                to_target = target - world_path
                bearing = np.arctan2(to_target[..., 1], to_target[..., 0]) - (me[2] + yaw)
                facing = np.abs(np.angle(np.exp(1j * bearing))) / np.pi  # 0 facing it, 1 away
                blocked = np.isinf(scores)
                scores = (gap + cfg.facing_weight * facing) @ discounts
                scores = scores + cfg.collision_penalty * (collisions @ discounts)
                scores[blocked] = np.inf
        action = int(np.argmin(scores))
        self.follower.commit(agent, action)
        return action

    @staticmethod
    def _to_world(pose: np.ndarray, path: np.ndarray) -> np.ndarray:
        """The follower's lookahead ``(A, H, 2)``, in the tracker's frame, in world coordinates."""
        c, s = math.cos(pose[2]), math.sin(pose[2])
        x = pose[0] + c * path[..., 0] - s * path[..., 1]
        y = pose[1] + s * path[..., 0] + c * path[..., 1]
        return np.stack([x, y], axis=-1)

    def _waypoint(self, me: np.ndarray, target: np.ndarray) -> np.ndarray | None:
        """The point of the current path to steer at (replanned when due), or ``None``: no path."""
        cfg = self.config
        if not self._path or self._since_plan >= cfg.replan_every:
            self._path = self.plan(me, target) or []
            self._since_plan = 0
        self._since_plan += 1
        if not self._path:
            return None
        # Drop the points already reached, then steer at the farthest one in straight reach.
        while len(self._path) > 1 and np.linalg.norm(self._path[0] - me) < cfg.resolution:
            self._path.pop(0)
        best = self._path[0]
        for point in self._path:
            if np.linalg.norm(point - me) > cfg.lookahead_distance:
                break
            if _segment_free(self._grid, me, point):
                best = point
        # A carrot at the lookahead distance in the waypoint's direction: scored against a point a
        # few centimetres away, standing still would beat every move.
        gap = best - me
        norm = float(np.linalg.norm(gap))
        return me + gap * (cfg.lookahead_distance / norm) if norm > 1e-6 else best

    def goals(self, target: np.ndarray) -> np.ndarray:
        """``(K, 2)`` candidate goals around ``target``: free on the grid and seeing the target."""
        cfg = self.config
        angles = 2.0 * np.pi * np.arange(cfg.standoff_angles) / cfg.standoff_angles
        ring = np.array([[r * math.cos(a), r * math.sin(a)] for r in cfg.standoff_radii for a in angles])
        points = target + ring
        free = self._grid.free_at(points)
        keep = [
            p for p, ok in zip(points, free, strict=True) if ok and line_of_sight(self._env.scene, p, target)
        ]
        return np.array(keep).reshape(-1, 2)

    def plan(self, me: np.ndarray, target: np.ndarray, tries: int = 3) -> list[np.ndarray] | None:
        """A path of world points from ``me`` to the nearest reachable goal (:meth:`goals`), or
        ``None`` when none of the ``tries`` nearest is reachable."""
        if self._grid is None:
            raise RuntimeError("PrivilegedPlanner.plan needs a map: call observe_reset(env) first")
        goals = self.goals(target)
        if not len(goals):
            return None
        off = np.abs(np.linalg.norm(goals - target, axis=1) - RHO_STAR)
        order = np.argsort(np.linalg.norm(goals - me, axis=1) + 0.5 * off)
        start = self._grid.cell(me)
        for k in order[:tries]:
            cells = astar(self._grid.occupied, start, self._grid.cell(goals[k]))
            if cells is not None:
                return [self._grid.centre(c) for c in cells[1:]] or [goals[k]]
        return None


__all__ = ["PlannerConfig", "PrivilegedPlanner", "astar"]
