"""A hand-written privileged tracker: short-horizon lookahead on the target's grounded pose.

It is not a learned policy and it cheats (it reads the true relative poses, so it never mistakes a
distractor for the target): it is the check that the game can be won and a reference row for
evaluation tables. Each step it

1. reads the ``poses`` rows (row 1 the target): relative position ``rho (cos theta, sin theta)`` and
   heading ``phi`` of every present player in the tracker's frame;
2. estimates each player's speed from how its position moved since the last step, after undoing the
   tracker's own motion (dead-reckoned from its past actions through the env's smoothing filter);
3. for each of the 7 actions, held for ``horizon`` steps, predicts the tracker's path (filter and
   unicycle, nominal speed scale 1) and the other players' straight-line paths, and scores the
   path with the errors of the SPEC's reward distance, ``|rho - 2.5| / 2.5 + |theta| / 45 deg``, plus
   penalties for losing the target from view, standing next to another player, or a distractor
   in front of the target;
4. takes the action with the lowest discounted score.

The grounded state has no walls. When the target seems to move faster than any scripted player can,
the tracker's own assumed motion must be wrong, i.e. it is pushing against something: the
follower then assumes it stands still and stops driving in that direction for a while (backing
blind into a wall while the target walks past is how a naive follower loses it).

Why a lookahead and not a PD rule on ``(rho - 2.5, theta)`` picking the nearest action: the PD rule
lost 7 of 600 Nav-0 episodes in tuning (a target that turns round and walks past the tracker outruns
its 45 deg/s turn); this controller won all of 600 Nav-0 episodes (seeds 0..599) in the simple room.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sb3_avt.envs.constants import (
    ACTION_TABLE,
    DT,
    PLAYER_RADIUS,
    RHO_MAX,
    RHO_OBS_SCALE,
    RHO_STAR,
    SMOOTHING_ALPHA,
    THETA_MAX,
    VIEW_RANGE,
)
from sb3_avt.envs.dynamics import wrap_angle

#: Actions that move the tracker forward, and backward.
_FORWARD, _BACKWARD = [0, 2, 3], [1]


@dataclass(frozen=True)
class FollowerConfig:
    """Settings of :class:`PrivilegedFollower` (metres, seconds, degrees).

    Attributes:
        horizon: steps each action is held in the lookahead.
        discount: weight decay per lookahead step.
        view_margin_deg: a predicted bearing beyond this counts as leaving the view (the cone is 45).
        out_of_view_penalty: score added per step the target is predicted out of view or range.
        contact_distance: centre distance under which two players are counted as touching.
        contact_penalty: score added per step the tracker is predicted to touch another player.
        occlusion_penalty: score added per step a distractor is predicted in front of the target.
        occlusion_radius: a distractor whose centre passes this close to the line of sight to the
            target is counted as hiding it (a player's radius is 0.25).
        speed_smoothing: weight of the newest speed measurement in each player's running estimate.
        max_player_speed: fastest a scripted player moves (2.0 m/s x 1.2 jitter); a faster apparent
            target means the tracker did not move as commanded.
        blocked_steps: steps without backing up after the tracker was found blocked.
    """

    horizon: int = 8
    discount: float = 0.95
    view_margin_deg: float = 40.0
    out_of_view_penalty: float = 3.0
    contact_distance: float = 2.0 * PLAYER_RADIUS + 0.15
    contact_penalty: float = 1.0
    occlusion_penalty: float = 3.0
    occlusion_radius: float = 0.4
    speed_smoothing: float = 0.3
    max_player_speed: float = 2.5
    blocked_steps: int = 10

    def __post_init__(self) -> None:
        if self.horizon < 1:
            raise ValueError(f"horizon={self.horizon} invalid; valid: a positive int")
        if not 0.0 < self.speed_smoothing <= 1.0:
            raise ValueError(f"speed_smoothing={self.speed_smoothing} invalid; valid: in (0, 1]")


@dataclass
class _Memory:
    """What the follower keeps between the steps of one episode, for one agent."""

    positions: np.ndarray  # (N, 2) last relative positions of the other players
    speeds: np.ndarray  # (N,) running speed estimates
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))  # own smoothed (v, w) estimate
    blocked: int = 0  # steps left without moving in the blocked direction
    blocked_actions: list[int] = field(default_factory=list)


def _read(obs: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Relative positions ``(N, 2)`` and heading vectors ``(N, 2)`` of the other present players."""
    if not isinstance(obs, Mapping) or "poses" not in obs:
        raise TypeError(
            "PrivilegedFollower reads the grounded state: use observation='state' or 'both' "
            f"(got {type(obs).__name__} without a 'poses' key)"
        )
    poses = np.asarray(obs["poses"], dtype=np.float64)
    present = int(np.asarray(obs["mask"]).sum())
    rows = poses[1:present]  # row 0 is the tracker itself
    rho = rows[:, 0] / RHO_OBS_SCALE
    return rho[:, None] * rows[:, 1:3], rows[:, 3:5]


def _rotate(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])


def _tracker_rollouts(velocity: np.ndarray, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """Positions ``(A, H, 2)`` and headings ``(A, H)`` of the tracker holding each action ``H`` steps."""
    decay = SMOOTHING_ALPHA ** np.arange(1, horizon + 1)  # the filter's closed form
    vel = decay[None, :, None] * velocity + (1.0 - decay)[None, :, None] * ACTION_TABLE[:, None, :]
    yaw = np.cumsum(vel[..., 1] * DT, axis=1)
    step = vel[..., 0:1] * DT * np.stack([np.cos(yaw), np.sin(yaw)], axis=-1)
    return np.cumsum(step, axis=1), yaw


class PrivilegedFollower:
    """An :class:`~sb3_avt.common.actors.Actor` that follows the target using the grounded state.

    Works on the ``"state"`` and ``"both"`` observations (it reads ``poses`` and ``mask``). Also usable
    as a plain function of one observation, ``follower(obs) -> action`` (one agent; call
    :meth:`reset` between episodes). Deterministic: the same observations give the same actions.

    Args:
        config: lookahead settings; the defaults won 600 of 600 Nav-0 episodes in the simple room.
    """

    def __init__(self, config: FollowerConfig | None = None) -> None:
        self.config = config or FollowerConfig()
        self._memory: dict[str, _Memory] = {}

    def reset(self, agents: Sequence[str] | None = None) -> None:
        """Forget the previous episode of ``agents`` (all agents when ``None``, e.g. ``reset()``).

        Other agents keep their memory: one follower may drive the trackers of several games (the
        batched evaluator, self-play), each agent name standing for one game's tracker.
        """
        if agents is None:
            self._memory = {}
            return
        for agent in agents:
            self._memory.pop(agent, None)

    def forget(self, agents: Sequence[str]) -> None:
        """Drop the memory of agents that left."""
        self.reset(agents)

    def act(self, observations: Mapping[str, Any]) -> dict[str, int]:
        """One action per agent from its grounded-state observation."""
        return {agent: self._act(agent, obs) for agent, obs in observations.items()}

    def __call__(self, observation: Mapping[str, Any]) -> int:
        return self._act("tracker", observation)

    def _act(self, agent: str, obs: Mapping[str, Any]) -> int:
        scores, _, _ = self.scores(agent, obs)
        action = int(np.argmin(scores))
        self.commit(agent, action)
        return action

    def scores(
        self, agent: str, obs: Mapping[str, Any], own_motion: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Read one observation of ``agent`` and score the 7 actions (lower is better; ``inf``: not
        allowed now), with the lookahead paths ``(7, H, 2)`` and headings ``(7, H)`` of the tracker
        in its own frame that they were scored on. Call :meth:`commit` with the action taken (a
        planner adds its own terms to the scores before choosing, :mod:`sb3_avt.baselines.planner`).

        ``own_motion``: the tracker's true ``(v, w)`` of its last move (``v`` 0 when a contact kept
        it in place), for a caller that knows it; the follower then needs no dead reckoning and
        never finds itself blocked by mistake."""
        cfg = self.config
        positions, headings = _read(obs)
        memory = self._memory.get(agent)
        if memory is None:
            memory = self._memory[agent] = _Memory(positions=positions, speeds=np.ones(len(positions)))
        else:
            if own_motion is not None:
                memory.velocity = np.asarray(own_motion, dtype=np.float64)
            self._update_speeds(memory, positions)
        memory.positions = positions
        path, yaw = _tracker_rollouts(memory.velocity, cfg.horizon)
        scores = self._score(path, yaw, positions, headings, memory.speeds)
        if memory.blocked > 0:
            memory.blocked -= 1
            scores[memory.blocked_actions] = np.inf
        return scores, path, yaw

    def commit(self, agent: str, action: int) -> None:
        """Record that ``agent`` took ``action`` after :meth:`scores` (its own motion estimate)."""
        memory = self._memory[agent]
        memory.velocity = SMOOTHING_ALPHA * memory.velocity + (1.0 - SMOOTHING_ALPHA) * ACTION_TABLE[action]

    def _update_speeds(self, memory: _Memory, positions: np.ndarray) -> None:
        """Measure the players' speeds, undoing the tracker's own (assumed) motion since last step."""
        cfg = self.config
        v, w = memory.velocity
        turn = w * DT
        # The tracker turned, then moved along its new heading (dynamics.integrate).
        still = _rotate(positions, turn)
        moved = still + v * DT * np.array([math.cos(turn), math.sin(turn)])
        speed = np.linalg.norm(moved - memory.positions, axis=1) / DT
        if len(speed) and speed[0] > cfg.max_player_speed:
            speed_still = np.linalg.norm(still - memory.positions, axis=1) / DT
            if speed_still[0] < speed[0]:
                # Blocked: the tracker did not move as commanded (a wall or a player in its way).
                speed = speed_still
                memory.velocity = np.array([0.0, w])
                memory.blocked = cfg.blocked_steps
                memory.blocked_actions = _FORWARD if v > 0.0 else _BACKWARD
        speed = np.minimum(speed, cfg.max_player_speed)
        memory.speeds = (1.0 - cfg.speed_smoothing) * memory.speeds + cfg.speed_smoothing * speed

    def _score(
        self,
        path: np.ndarray,
        yaw: np.ndarray,
        positions: np.ndarray,
        headings: np.ndarray,
        speeds: np.ndarray,
    ) -> np.ndarray:
        """Discounted lookahead score ``(A,)`` of each action (lower is better)."""
        cfg = self.config
        steps = np.arange(1, cfg.horizon + 1) * DT
        others = positions[None] + steps[:, None, None] * (speeds[:, None] * headings)[None]  # (H, N, 2)
        rel = others[None] - path[:, :, None, :]  # (A, H, N, 2)
        rho = np.hypot(rel[..., 0], rel[..., 1])
        bearing = wrap_angle(np.arctan2(rel[..., 1], rel[..., 0]) - yaw[..., None])
        rho_t, theta_t = rho[..., 0], bearing[..., 0]
        cost = np.abs(rho_t - RHO_STAR) / RHO_MAX + np.abs(theta_t) / THETA_MAX
        # Out of view: a step penalty plus the excess bearing, so that turning back is worth it even
        # when no action brings the target back within the horizon.
        excess = np.maximum(0.0, np.abs(theta_t) - math.radians(cfg.view_margin_deg))
        out_of_view = (excess > 0.0) | (rho_t > VIEW_RANGE - 0.5)
        cost = cost + cfg.out_of_view_penalty * (out_of_view + excess / THETA_MAX)
        cost = cost + cfg.contact_penalty * (rho < cfg.contact_distance).any(axis=-1)
        if rho.shape[-1] > 1:
            rho_d = rho[..., 1:]
            gap = np.abs(wrap_angle(bearing[..., 1:] - theta_t[..., None]))
            hides = gap < np.arctan2(cfg.occlusion_radius, np.maximum(rho_d, 1e-6))
            blocking = (rho_d < rho_t[..., None]) & hides
            cost = cost + cfg.occlusion_penalty * blocking.any(axis=-1)
        return cost @ (cfg.discount ** np.arange(cfg.horizon))


__all__ = ["FollowerConfig", "PrivilegedFollower"]
