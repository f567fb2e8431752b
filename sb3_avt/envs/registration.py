"""gymnasium ids of the tracker's single-agent views, so that ``gymnasium.make`` tools reach them.

``import sb3_avt`` registers (:mod:`sb3_avt.registration`), in the namespace ``sb3_avt``, the
paper's Nav-x settings (the target and ``x`` distractors on the scripted navigator, the learner is
the tracker) in each scene:

=====================================  ============  =========================
id                                     scene         distractors
=====================================  ============  =========================
``sb3_avt/Nav-0-v0`` .. ``Nav-4-v0``   simple_room   0 .. 4
``sb3_avt/Urban-Nav-0-v0`` ..          urban         0 .. 4
``sb3_avt/Parking-Nav-0-v0`` ..        parking       0 .. 4
=====================================  ============  =========================

Keyword arguments of ``gymnasium.make`` go to :class:`~sb3_avt.envs.config.EnvConfig` (for example
``observation="image"``, ``image_size=120``, ``augment=True``, ``max_steps=500``), and
``render_mode="rgb_array"`` renders the tracker's first-person view (10 fps: a step is 0.1 s).
The env truncates at ``max_steps`` itself, so no ``TimeLimit`` is added. gymnasium 1.x has no
plugin entry points; a tool that takes an id only reaches them with the module prefix, which
imports the package first::

    env = gymnasium.make("sb3_avt:sb3_avt/Nav-2-v0", observation="image")

(rl-baselines3-zoo: ``--env sb3_avt/Nav-2-v0 --gym-packages sb3_avt``.) Meta-x (target and
distractors drawn from a pool every episode) needs a pool and is the SB3 ``VecEnv``
:class:`~sb3_avt.selfplay.vec_env.SelfPlayVecEnv`, not a registered id.
"""

from __future__ import annotations

from typing import Any

from sb3_avt.envs.config import EnvConfig
from sb3_avt.envs.single_agent import SingleAgentEnv
from sb3_avt.envs.tracking_env import TRACKER, TrackingParallelEnv


def make_nav_env(
    scene: str = "simple_room", num_distractors: int = 2, render_mode: str | None = None, **kwargs: Any
) -> SingleAgentEnv:
    """The tracker's view of a Nav-x game (the registered ids' entry point); ``kwargs``: ``EnvConfig``'s.

    Raises:
        ValueError: a bad ``EnvConfig`` value, or ``scripted`` given (Nav-x fixes it).
    """
    if "scripted" in kwargs:
        raise ValueError("scripted is fixed in a Nav-x env (target and distractors); leave it out")
    config = EnvConfig(
        scene=scene, num_distractors=num_distractors, scripted=("target", "distractor"), **kwargs
    )
    return SingleAgentEnv(TrackingParallelEnv(config, render_mode=render_mode), TRACKER)
