"""gymnasium ids of the tracker's single-agent views, registered at ``import sb3_avt``.

This module imports gymnasium only (registering must not load PyBullet); the envs are built by
:func:`sb3_avt.envs.registration.make_nav_env`, which the ids name. See that module for the ids,
their keyword arguments and how tools reach them.
"""

from __future__ import annotations

import gymnasium as gym

NAMESPACE = "sb3_avt"
#: id prefix per scene (the training room has none).
SCENE_PREFIXES = {"simple_room": "", "urban": "Urban-", "parking": "Parking-"}
#: distractor counts of Nav-x (``sb3_avt.envs.MAX_DISTRACTORS`` is 4; a test pins the two together).
NAV_DISTRACTORS = range(5)
ENTRY_POINT = "sb3_avt.envs.registration:make_nav_env"


def env_ids() -> list[str]:
    """Every id :func:`register_envs` registers, in scene then distractor order."""
    return [f"{NAMESPACE}/{prefix}Nav-{x}-v0" for prefix in SCENE_PREFIXES.values() for x in NAV_DISTRACTORS]


def register_envs() -> list[str]:
    """Register the ids of :func:`env_ids` (those already registered are left alone); returns them."""
    for scene, prefix in SCENE_PREFIXES.items():
        for x in NAV_DISTRACTORS:
            env_id = f"{NAMESPACE}/{prefix}Nav-{x}-v0"
            if env_id not in gym.registry:
                gym.register(
                    env_id,
                    entry_point=ENTRY_POINT,
                    kwargs={"scene": scene, "num_distractors": x},
                    max_episode_steps=None,  # the env truncates at its own max_steps
                )
    return env_ids()
