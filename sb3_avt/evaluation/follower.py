"""A hand-written privileged tracker: a PD controller on the target's grounded pose.

It is not a learned policy and it cheats (it reads the target's true relative pose, so it never
confuses the target with a distractor): it is the sanity check that the game can be won and the
reference an evaluation table can be read against. Each step it

1. reads row 1 of ``poses`` (the target, ``(rho / 2.5, cos theta, sin theta, ...)``);
2. wants a linear speed ``kp_rho (rho - 2.5) + kd_rho d rho/dt`` and an angular speed
   ``kp_theta theta + kd_theta d theta/dt`` (the derivatives are finite differences over one step);
3. picks the Discrete(7) action whose command brings the tracker's smoothed velocity (the env's
   ``v_t = 0.6 v_{t-1} + 0.4 v_cmd``, tracked from its own past commands) closest to the wanted one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sb3_avt.envs.constants import ACTION_TABLE, DT, HALF_FOV, RHO_STAR, SMOOTHING_ALPHA
from sb3_avt.envs.dynamics import wrap_angle

#: Row of the target in the grounded state's ``poses``.
_TARGET_ROW = 1
_MAX_LINEAR = float(np.abs(ACTION_TABLE[:, 0]).max())
_MAX_ANGULAR = float(np.abs(ACTION_TABLE[:, 1]).max())


@dataclass(frozen=True)
class FollowerGains:
    """Gains of :class:`PrivilegedFollower` (SI units: m, rad, s).

    Attributes:
        kp_rho: m/s of forward speed per metre of distance error ``rho - 2.5``.
        kd_rho: m/s per m/s of the distance's rate of change.
        kp_theta: rad/s of turn per radian of bearing ``theta``.
        kd_theta: rad/s per rad/s of the bearing's rate of change.
        angular_weight: weight of the angular error against the linear one (m/s per rad/s) when
            choosing the nearest action.
    """

    kp_rho: float = 2.0
    kd_rho: float = 0.5
    kp_theta: float = 3.0
    kd_theta: float = 0.3
    angular_weight: float = 2.0
    edge_weight: float = 0.0


class PrivilegedFollower:
    """An :class:`~sb3_avt.common.actors.Actor` that follows the target using the grounded state.

    Works on the ``"state"`` and ``"both"`` observations (it reads the ``poses`` key). Also usable as a
    plain function of one observation: ``follower(obs) -> action`` (one agent, call :meth:`reset`
    between episodes).

    Args:
        gains: controller gains; the defaults reach SR 1.0 in Nav-0 of the simple room.
    """

    def __init__(self, gains: FollowerGains | None = None) -> None:
        self.gains = gains or FollowerGains()
        self._memory: dict[str, tuple[float, float, np.ndarray]] = {}

    def reset(self, agents: Sequence[str] = ()) -> None:
        """Forget the previous episode (the derivative terms and the velocity estimate)."""
        self._memory = {}

    def act(self, observations: Mapping[str, Any]) -> dict[str, int]:
        """One action per agent from its grounded-state observation."""
        return {agent: self._act(agent, obs) for agent, obs in observations.items()}

    def __call__(self, observation: Mapping[str, Any]) -> int:
        return self._act("tracker", observation)

    def _act(self, agent: str, obs: Mapping[str, Any]) -> int:
        if not isinstance(obs, Mapping) or "poses" not in obs:
            raise TypeError(
                "PrivilegedFollower reads the grounded state: use observation='state' or 'both' "
                f"(got {type(obs).__name__} without a 'poses' key)"
            )
        row = np.asarray(obs["poses"])[_TARGET_ROW]
        rho = float(row[0]) * RHO_STAR  # poses scale rho by 1 / 2.5 m
        theta = math.atan2(float(row[2]), float(row[1]))
        g = self.gains
        previous = self._memory.get(agent)
        if previous is None:
            d_rho = d_theta = 0.0
            velocity = np.zeros(2)
        else:
            d_rho = (rho - previous[0]) / DT
            d_theta = float(wrap_angle(theta - previous[1])) / DT
            velocity = previous[2]
        want_v = np.clip(g.kp_rho * (rho - RHO_STAR) + g.kd_rho * d_rho, -_MAX_LINEAR, _MAX_LINEAR)
        want_w = np.clip(g.kp_theta * theta + g.kd_theta * d_theta, -_MAX_ANGULAR, _MAX_ANGULAR)
        reached = SMOOTHING_ALPHA * velocity + (1.0 - SMOOTHING_ALPHA) * ACTION_TABLE
        weight = g.angular_weight * (1.0 + g.edge_weight * (theta / HALF_FOV) ** 2)
        cost = (reached[:, 0] - want_v) ** 2 + (weight * (reached[:, 1] - want_w)) ** 2
        action = int(np.argmin(cost))
        self._memory[agent] = (rho, theta, reached[action])
        return action


__all__ = ["FollowerGains", "PrivilegedFollower"]
