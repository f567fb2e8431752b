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


def integer_value(value: object) -> int | None:
    """``value`` as an int if it is an integer, else ``None``.

    Integers are Python ints and numpy integer scalars, and 0-d numpy integer arrays (what SB3's
    ``predict`` returns for one observation). Not integers: bools, floats (even ``3.0``), strings,
    arrays with a shape (``array([3])``), ``None``.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        return None
    return int(value)


def check_action(agent: str, action: object) -> int:
    """The action as an int in ``0..6``, or a ``ValueError`` naming the agent and the bad value.

    Only integers are actions (see :func:`integer_value`): ``2.5``, ``"2"``, ``True`` or
    ``array([3])`` are refused rather than truncated or unwrapped.
    """
    a = integer_value(action)
    if a is None or not 0 <= a < NUM_ACTIONS:
        raise ValueError(
            f"action of {agent!r} must be an int in Discrete({NUM_ACTIONS}) (0..{NUM_ACTIONS - 1}; a Python "
            f"or numpy integer), got {action!r} of type {type(action).__name__}"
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
