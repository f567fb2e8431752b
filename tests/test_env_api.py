"""PettingZoo API conformance, seeding, determinism and the single-agent views."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from sb3_avt.common.actors import CallableActor, RandomActor
from sb3_avt.envs import SingleAgentEnv, parallel_env
from sb3_avt.envs.constants import NUM_ACTIONS


@pytest.mark.parametrize(
    "kwargs",
    [
        {"num_distractors": (0, 4)},
        {"num_distractors": (1, 2), "observation": "both", "image_size": 48},
        {"scene": "urban", "observation": "image", "image_size": 40},
        {"scene": "parking", "scripted": ("target",)},
    ],
)
@pytest.mark.filterwarnings("ignore:reset options \\['options'\\] unknown")  # the API test's own probe
def test_parallel_api(kwargs):
    env = parallel_env(**kwargs)
    try:
        parallel_api_test(env, num_cycles=60)
    finally:
        env.close()


def test_parallel_seed():
    parallel_seed_test(lambda: parallel_env(num_distractors=(0, 4)))


def _rollout(seed: int, steps: int = 60, **kwargs):
    env = parallel_env(**kwargs)
    rng = np.random.default_rng(123)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    try:
        for _ in range(steps):
            if not env.agents:
                break
            obs, rew, *_ = env.step({a: int(rng.integers(7)) for a in env.agents})
            out.append((obs, rew))
    finally:
        env.close()
    return out


def _equal(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))
    return bool(np.array_equal(a, b))


def test_fixed_seed_is_deterministic_including_images():
    kwargs = {"num_distractors": (0, 3), "observation": "both", "image_size": 48, "augment": True}
    first = _rollout(7, **kwargs)
    assert _equal(first, _rollout(7, **kwargs))
    assert not _equal(first, _rollout(8, **kwargs))


def test_distractor_count_varies_per_episode_within_range():
    env = parallel_env(num_distractors=(1, 3))
    counts = set()
    for s in range(30):
        env.reset(seed=s)
        counts.add(env.num_distractors)
        assert env.agents == ["tracker", "target"] + [f"distractor_{j}" for j in range(env.num_distractors)]
    env.close()
    assert counts == {1, 2, 3}
    assert env.possible_agents == ["tracker", "target", "distractor_0", "distractor_1", "distractor_2"]


def test_spaces_are_fixed_shape_and_obs_fit():
    env = parallel_env(num_distractors=(0, 4), observation="both", image_size=64)
    obs, _ = env.reset(seed=0)
    for agent, o in obs.items():
        assert env.observation_space(agent).contains(o), agent
    assert obs["tracker"]["image"].shape == (64, 64, 3)
    assert obs["target"]["poses"].shape == (6, 5)
    n = 2 + env.num_distractors
    np.testing.assert_array_equal(obs["target"]["mask"], [1] * n + [0] * (6 - n))
    # The observer's own row is (0, 1, 0, 1, 0); the target is row 1 of the tracker's sequence.
    np.testing.assert_allclose(obs["tracker"]["poses"][0], [0, 1, 0, 1, 0])
    np.testing.assert_allclose(obs["target"]["poses"][1], [0, 1, 0, 1, 0])
    assert np.all(obs["tracker"]["poses"][n:] == 0)
    env.close()


def test_scripted_roles_leave_only_the_tracker():
    env = parallel_env(num_distractors=2, scripted=("target", "distractor"))
    env.reset(seed=0)
    assert env.agents == ["tracker"]
    start = env.world_poses()
    for _ in range(20):
        env.step({"tracker": 6})
    moved = np.linalg.norm(env.world_poses()[1:, :2] - start[1:, :2], axis=1)
    assert np.all(moved > 0.1), "the navigator should move target and distractors"
    env.close()


def test_tracker_acts_first_for_target_learner():
    seen = []

    def tracker_policy(obs):
        return 4

    env = SingleAgentEnv(
        parallel_env(num_distractors=1),
        "target",
        {
            "tracker": CallableActor(tracker_policy),
            "distractor": RandomActor(np.random.default_rng(0), NUM_ACTIONS),
        },
    )
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        seen.append(int(np.argmax(obs["tracker_action"])))
        obs, *_ = env.step(6)
    assert seen == [4] * 5
    env.close()


def test_single_agent_view_requires_actors_for_unscripted_roles():
    with pytest.raises(ValueError, match="no actor for roles"):
        SingleAgentEnv(parallel_env(num_distractors=1), "tracker")
    with pytest.raises(ValueError, match="unknown agent"):
        SingleAgentEnv(parallel_env(scripted=("target", "distractor")), "target")


def test_single_agent_view_runs_with_sb3_checker():
    from stable_baselines3.common.env_checker import check_env

    env = SingleAgentEnv(parallel_env(num_distractors=(0, 2), scripted=("target", "distractor")), "tracker")
    check_env(env, skip_render_check=True)
    env.close()


def test_opponents_see_the_learner_trackers_action_of_the_same_step():
    seen = []

    class Recorder:
        def reset(self, agents):
            pass

        def act(self, observations):
            seen.append(int(np.argmax(observations["target"]["tracker_action"])))
            return {a: 6 for a in observations}

    env = SingleAgentEnv(parallel_env(num_distractors=0), "tracker", {"target": Recorder()})
    env.reset(seed=0)
    for action in (3, 5, 0, 2):
        env.step(action)
    assert seen == [3, 5, 0, 2]
    env.close()
