"""Relative poses in an agent's polar frame, the reward distance and the rewards of the SPEC.

Worked example (the env docstring repeats it): the target 3.0 m ahead at 9 degrees left of the
tracker's heading gives ``d = |3.0 - 2.5| / 2.5 + 9 / 45 = 0.2 + 0.2 = 0.4``, so the tracker earns
``1 - 0.4 = 0.6``, the target ``-0.6``, and a distractor standing where ``d = 1.5`` earns
``-0.6 - 1.5 = -2.1`` (each minus 1 more on a step it collides).
"""

from __future__ import annotations

import numpy as np

from sb3_avt.envs.constants import RHO_MAX, RHO_STAR, THETA_MAX, THETA_STAR
from sb3_avt.envs.dynamics import wrap_angle


def relative_polar(poses: np.ndarray, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance ``rho``, bearing ``theta`` and relative heading ``phi`` of every agent in agent ``i``'s frame."""
    dx = poses[:, 0] - poses[i, 0]
    dy = poses[:, 1] - poses[i, 1]
    rho = np.hypot(dx, dy)
    theta = wrap_angle(np.arctan2(dy, dx) - poses[i, 2])
    phi = wrap_angle(poses[:, 2] - poses[i, 2])
    theta = np.where(rho > 0.0, theta, 0.0)
    return rho, theta, phi


def tracking_distance(rho: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``d(1, i) = |rho - rho*| / rho_max + |theta - theta*| / theta_max`` (tracker-centric frame)."""
    return np.abs(rho - RHO_STAR) / RHO_MAX + np.abs(theta - THETA_STAR) / THETA_MAX


def game_rewards(d: np.ndarray, collided: np.ndarray, penalty: float | np.ndarray) -> np.ndarray:
    """Rewards of all agents from their tracker-centric distances ``d`` (row 0 the tracker, unused).

    ``r1 = 1 - d(1,2)``, ``r2 = -r1``, ``r3^j = r2 - d(1,j)``, plus ``penalty`` for each agent that
    collided (one number for all, or one per agent).
    """
    r = np.empty(len(d))
    r[0] = 1.0 - d[1]
    r[1] = -r[0]
    r[2:] = r[1] - d[2:]
    return r + penalty * collided
