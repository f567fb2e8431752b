"""Agent motion: the Discrete(7) action table, the smoothing filter and unicycle integration.

Pure numpy over arrays of agents, so one call moves everybody. Poses are ``(x, y, yaw)`` rows.
"""

from __future__ import annotations

import numpy as np

from sb3_avt.envs.constants import (
    ACTION_TABLE,
    ANGULAR_SCALE_RANGE,
    DT,
    LINEAR_SCALE_RANGE,
    NUM_ACTIONS,
    SMOOTHING_ALPHA,
)


def check_action(agent: str, action: object) -> int:
    """The action as an int in ``0..6``, or a ``ValueError`` naming the agent and the bad value."""
    try:
        a = int(np.asarray(action).item())
    except (TypeError, ValueError):
        raise ValueError(
            f"action of {agent!r} must be an int in Discrete({NUM_ACTIONS}), got {action!r}"
        ) from None
    if a != np.asarray(action).item() or not 0 <= a < NUM_ACTIONS:
        raise ValueError(
            f"action of {agent!r} must be an int in Discrete({NUM_ACTIONS}) (0..{NUM_ACTIONS - 1}), got {action!r}"
        )
    return a


def draw_speed_scales(rng: np.random.Generator, n: int) -> np.ndarray:
    """Per-episode (linear, angular) speed multipliers, one row per agent."""
    lin = rng.uniform(*LINEAR_SCALE_RANGE, size=n)
    ang = rng.uniform(*ANGULAR_SCALE_RANGE, size=n)
    return np.column_stack([lin, ang])


def command_of(actions: np.ndarray, scales: np.ndarray) -> np.ndarray:
    """(linear, angular) commands of discrete actions under per-agent speed scales."""
    return ACTION_TABLE[actions] * scales


def smooth(previous: np.ndarray, command: np.ndarray, alpha: float = SMOOTHING_ALPHA) -> np.ndarray:
    """The SPEC's first-order filter: ``v_t = alpha * v_{t-1} + (1 - alpha) * v_cmd``."""
    return alpha * previous + (1.0 - alpha) * command


def integrate(poses: np.ndarray, velocities: np.ndarray, dt: float = DT) -> np.ndarray:
    """Unicycle step: turn by ``w dt``, then move ``v dt`` along the new heading."""
    yaw = wrap_angle(poses[:, 2] + velocities[:, 1] * dt)
    out = np.empty_like(poses)
    out[:, 0] = poses[:, 0] + velocities[:, 0] * dt * np.cos(yaw)
    out[:, 1] = poses[:, 1] + velocities[:, 0] * dt * np.sin(yaw)
    out[:, 2] = yaw
    return out


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Angles wrapped to ``[-pi, pi)``."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi
