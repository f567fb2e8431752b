"""The privileged planner (issue 39): A* on a grid, goals that see the target, closed-loop runs."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_avt.baselines.planner import PlannerConfig, PrivilegedPlanner, astar
from sb3_avt.envs import TRACKER, parallel_env
from sb3_avt.envs.occupancy import line_of_sight
from sb3_avt.evaluation.trackers import resolve_tracker
from sb3_avt.measure.runner import evaluate


def test_astar_goes_round_a_box_and_never_cuts_its_corners():
    occupied = np.zeros((9, 9), dtype=bool)
    occupied[1:8, 4] = True  # a wall with gaps at rows 0 and 8
    path = astar(occupied, (4, 1), (4, 7))
    assert path is not None and path[0] == (4, 1) and path[-1] == (4, 7)
    assert not any(occupied[c] for c in path)
    assert any(c[0] in (0, 8) for c in path)  # through a gap
    for (i, j), (k, m) in zip(path, path[1:], strict=False):
        assert max(abs(i - k), abs(j - m)) == 1
        if i != k and j != m:
            assert not occupied[i, m] and not occupied[k, j]


def test_astar_says_none_when_the_goal_is_walled_off():
    occupied = np.zeros((5, 5), dtype=bool)
    occupied[:, 2] = True
    assert astar(occupied, (2, 0), (2, 4)) is None
    assert astar(occupied, (2, 0), (2, 2)) is None  # an occupied goal


def _behind_a_box(seed_from: int = 0):
    """A game with one random box, the tracker on one side of it and a standing target on the other."""
    env = parallel_env(num_distractors=0, random_obstacles=1, scripted=("distractor",))
    for seed in range(seed_from, seed_from + 200):
        env.reset(seed=seed)
        box = env.scene.obstacles[-1]
        me = np.array([box.x - box.hx - 1.2, box.y, 0.0])
        target = np.array([box.x + box.hx + 1.2, box.y, np.pi])
        if env.scene.is_free(me[:2], 0.4) and env.scene.is_free(target[:2], 0.4) and box.h > 1.6:
            env.set_world_poses(np.stack([me, target]))
            if not env.visible[1]:
                return env, seed
    raise AssertionError("no seed put a tall box between the two")


def test_the_plan_goes_round_the_box_to_a_place_that_sees_the_target():
    env, _ = _behind_a_box()
    planner = PrivilegedPlanner()
    planner.observe_reset(env)
    poses = env.world_poses()
    path = planner.plan(poses[0, :2], poses[1, :2])
    assert path is not None
    assert line_of_sight(env.scene, path[-1], poses[1, :2])
    assert all(env.scene.is_free(p, 0.25) for p in path)
    assert not line_of_sight(env.scene, poses[0, :2], poses[1, :2])
    env.close()


def test_it_walks_round_the_box_until_it_sees_a_standing_target():
    env, _ = _behind_a_box()
    planner = PrivilegedPlanner()
    planner.reset()
    planner.observe_reset(env)
    obs = env._observations()
    seen = []
    for _ in range(80):
        action = planner.act({TRACKER: obs[TRACKER]})[TRACKER]
        obs, *_ = env.step({TRACKER: action, "target": 6})
        seen.append(bool(env.visible[1]))
    assert any(seen[:60]) and all(seen[-10:])
    assert planner.planned_steps > 0
    env.close()


def test_planner_is_deterministic_and_selectable_by_name():
    kwargs = {"random_obstacles": 3}
    runs = [
        evaluate(
            resolve_tracker("planner").make(0), "nav-2", 2, seed=9000000, env_kwargs=kwargs, progress=False
        )
        for _ in range(2)
    ]
    assert [r.episode_return for r in runs[0].records] == [r.episode_return for r in runs[1].records]
    assert resolve_tracker("planner").label == "privileged planner"


def test_without_the_env_it_says_what_to_call():
    with pytest.raises(RuntimeError, match="observe_reset"):
        PrivilegedPlanner()({"poses": np.zeros((6, 5)), "mask": np.ones(6)})
    with pytest.raises(ValueError, match="replan_every"):
        PlannerConfig(replan_every=0)
