"""The privileged follower: it wins Nav-0, reads only the grounded state, and is deterministic."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_avt.baselines.follower import FollowerConfig, PrivilegedFollower
from sb3_avt.envs import parallel_env
from sb3_avt.envs.constants import NUM_ACTIONS
from sb3_avt.measure.runner import evaluate


def test_follower_wins_nav0():
    result = evaluate(PrivilegedFollower(), "nav-0", n_episodes=10, seed=0, progress=False)
    assert result.summary["SR"] == 1.0
    assert result.summary["EL"] == 500.0
    assert result.summary["AR"] > 300.0  # about 0.75 of the best possible 500


def _actions(observation: str, steps: int = 40) -> list[int]:
    env = parallel_env(
        num_distractors=2,
        observation=observation,
        image_size=32,
        max_steps=steps,
        scripted=("target", "distractor"),
        renderer="tiny",
    )
    follower, actions = PrivilegedFollower(), []
    try:
        obs, _ = env.reset(seed=4)
        follower.reset(["tracker"])
        while env.agents:
            actions.append(follower.act({"tracker": obs["tracker"]})["tracker"])
            obs, *_ = env.step({"tracker": actions[-1]})
    finally:
        env.close()
    return actions


def test_follower_reads_the_state_keys_of_both():
    state = _actions("state")
    assert state == _actions("both")
    assert all(0 <= a < NUM_ACTIONS for a in state)


def test_follower_rejects_images():
    with pytest.raises(TypeError, match="grounded state"):
        PrivilegedFollower()(np.zeros((32, 32, 3), dtype=np.uint8))


def test_follower_reset_forgets_the_episode():
    env = parallel_env(num_distractors=1, scripted=("target", "distractor"))
    try:
        obs, _ = env.reset(seed=1)
        first = obs["tracker"]
        for _ in range(5):
            obs, *_ = env.step({"tracker": 0})
    finally:
        env.close()
    follower = PrivilegedFollower()
    a = follower(first)
    follower(obs["tracker"])
    follower.reset()
    assert follower(first) == a
    assert isinstance(a, int)


def test_follower_config_is_validated():
    with pytest.raises(ValueError, match="horizon"):
        FollowerConfig(horizon=0)
    with pytest.raises(ValueError, match="speed_smoothing"):
        FollowerConfig(speed_smoothing=0.0)


def test_reset_clears_only_the_named_agents():
    follower = PrivilegedFollower()
    env = parallel_env(num_distractors=0, scripted=("target",))
    obs, _ = env.reset(seed=2)
    follower.act({"0:tracker": obs["tracker"], "1:tracker": obs["tracker"]})
    follower.reset(["0:tracker"])
    assert set(follower._memory) == {"1:tracker"}
    follower.reset()
    assert follower._memory == {}
    env.close()
