"""The scripted navigator of the SPEC (the "Nav-x" opponents): wander between random goals.

Pick a uniform goal in free space and head to it, turning at most 30 degrees a step; speed drawn
from [0.5, 2.0) m/s, jittered by ``x (1 + 0.2 U(-1, 1))`` each step and redrawn with probability
5 % a step; a new goal when within 0.5 m, when stuck (moved < 3 cm in a step) or after 1000 steps.
Its commands are velocities, not Discrete(7) actions, and are not smoothed.
"""

from __future__ import annotations

import math

import numpy as np

from sb3_avt.envs.constants import (
    DT,
    NAV_GOAL_RADIUS,
    NAV_GOAL_TIMEOUT,
    NAV_MAX_TURN,
    NAV_SPEED_JITTER,
    NAV_SPEED_RANGE,
    NAV_SPEED_REDRAW_P,
    NAV_STUCK_DIST,
)
from sb3_avt.envs.scenes import SceneSpec


class Navigator:
    """Goal-wandering controller of one agent; all randomness comes from the ``rng`` it is given."""

    def __init__(self, scene: SceneSpec, rng: np.random.Generator) -> None:
        self.scene = scene
        self.rng = rng
        self.goal = np.zeros(2)
        self.speed = 0.0
        self.steps_on_goal = 0
        self.last_xy: tuple[float, float] | None = None

    def reset(self, pose: np.ndarray) -> None:
        """Start a new episode from ``pose``: a fresh goal and speed."""
        self.goal = self.scene.sample_free(self.rng)
        self.speed = float(self.rng.uniform(*NAV_SPEED_RANGE))
        self.steps_on_goal = 0
        self.last_xy = None

    def command(self, pose: np.ndarray) -> tuple[float, float]:
        """(linear m/s, angular rad/s) for this step from the agent's current ``(x, y, yaw)``."""
        x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
        stuck = (
            self.last_xy is not None and math.hypot(x - self.last_xy[0], y - self.last_xy[1]) < NAV_STUCK_DIST
        )
        near = math.hypot(self.goal[0] - x, self.goal[1] - y) < NAV_GOAL_RADIUS
        if near or stuck or self.steps_on_goal >= NAV_GOAL_TIMEOUT:
            self.goal = self.scene.sample_free(self.rng)
            self.steps_on_goal = 0
        self.steps_on_goal += 1
        self.last_xy = (x, y)
        if self.rng.random() < NAV_SPEED_REDRAW_P:
            self.speed = float(self.rng.uniform(*NAV_SPEED_RANGE))
        heading = math.atan2(self.goal[1] - y, self.goal[0] - x)
        turn = (heading - yaw + math.pi) % (2.0 * math.pi) - math.pi
        turn = max(-NAV_MAX_TURN, min(NAV_MAX_TURN, turn))
        v = self.speed * (1.0 + NAV_SPEED_JITTER * float(self.rng.uniform(-1.0, 1.0)))
        return v, turn / DT
