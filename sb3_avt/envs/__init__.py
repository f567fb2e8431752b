"""The tracking world: a PyBullet multi-agent game as a PettingZoo ``ParallelEnv``."""

from __future__ import annotations

from typing import Any

from sb3_avt.envs.config import EnvConfig
from sb3_avt.envs.constants import ACTION_NAMES, FLIP_ACTIONS, MAX_AGENTS, MAX_DISTRACTORS, NUM_ACTIONS
from sb3_avt.envs.navigator import Navigator
from sb3_avt.envs.observations import state_space, with_tracker_action
from sb3_avt.envs.scenes import SCENES, get_scene
from sb3_avt.envs.single_agent import SingleAgentEnv, role_of
from sb3_avt.envs.tracking_env import TARGET, TRACKER, EnvClosedError, TrackingParallelEnv, distractor_name


def parallel_env(render_mode: str | None = None, **kwargs: Any) -> TrackingParallelEnv:
    """Build the tracking game; keyword arguments are those of :class:`EnvConfig`.

    Example:
        >>> env = parallel_env(scene="simple_room", num_distractors=(0, 4), observation="state")
        >>> obs, infos = env.reset(seed=0)
    """
    return TrackingParallelEnv(EnvConfig(**kwargs), render_mode=render_mode)


__all__ = [
    "ACTION_NAMES",
    "FLIP_ACTIONS",
    "MAX_AGENTS",
    "MAX_DISTRACTORS",
    "NUM_ACTIONS",
    "SCENES",
    "SingleAgentEnv",
    "TARGET",
    "TRACKER",
    "EnvClosedError",
    "EnvConfig",
    "Navigator",
    "TrackingParallelEnv",
    "distractor_name",
    "get_scene",
    "parallel_env",
    "role_of",
    "state_space",
    "with_tracker_action",
]
