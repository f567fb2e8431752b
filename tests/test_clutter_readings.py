"""The tracker's clutter readings (issue 39): occupancy grid, target memory, obstacle counts drawn
per episode, and the clutter presets."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_avt.envs import EnvConfig, parallel_env
from sb3_avt.envs.constants import LOST_STEPS, OCCUPANCY_SIDE
from sb3_avt.envs.observations import TrackerView, memory_readings, state_space
from sb3_avt.envs.occupancy import egocentric_grid, egocentric_points
from sb3_avt.envs.scenes import Box, get_scene
from sb3_avt.policies.meta import PoseSequenceExtractor, meta_policy_kwargs
from sb3_avt.selfplay.config import MetaConfig


def test_off_by_default_the_spaces_are_unchanged():
    env = parallel_env(random_obstacles=2)
    space = env.observation_space("tracker")
    assert set(space.spaces) == set(state_space().spaces) == {"poses", "mask", "tracker_action"}
    assert space == state_space()
    obs, _ = env.reset(seed=1)
    assert set(obs["tracker"]) == {"poses", "mask", "tracker_action"}
    env.close()


@pytest.mark.parametrize("cells", [3, 12])
def test_shapes_and_only_the_tracker_reads_them(cells):
    env = parallel_env(occupancy_grid=cells, target_memory=True, num_distractors=1)
    obs, _ = env.reset(seed=2)
    tracker = obs["tracker"]
    assert tracker["occupancy"].shape == (cells, cells) and tracker["occupancy"].dtype == np.float32
    assert tracker["target_memory"].shape == (4,)
    assert env.observation_space("tracker").contains(tracker)
    for agent in ("target", "distractor_0"):
        assert set(obs[agent]) == {"poses", "mask", "tracker_action"}
    assert tracker["target_memory"][3] == 0.0  # the spawn puts the target in view
    env.close()


def test_an_obstacle_ahead_fills_the_cells_ahead_in_the_observers_frame():
    scene = dataclasses.replace(get_scene("simple_room"), obstacles=(Box(1.5, 0.0, 0.5, 0.5, 1.0, "x"),))
    points = egocentric_points(6)  # 1 m cells over 6 m: the box covers x 1..2, y -0.5..0.5
    grid = egocentric_grid(scene, np.array([0.0, 0.0, 0.0]), points)
    # a cell's 3 x 3 samples: all three along x inside the box, one of three along y
    assert grid[4, 2] == pytest.approx(3 / 9, abs=1e-6) and grid[4, 3] == pytest.approx(3 / 9, abs=1e-6)
    assert grid[:4].sum() == 0 and grid[5].sum() == 0  # nothing behind, beside or beyond
    # the same box to the observer's left after it turns right by 90 degrees
    turned = egocentric_grid(scene, np.array([0.0, 0.0, -np.pi / 2]), points)
    assert turned[2, 4] > 0 and turned[3, 4] > 0 and turned[4].sum() == 0
    # walls: at the room's edge, the cells beyond the wall are full
    edge = egocentric_grid(get_scene("simple_room"), np.array([4.5, 0.0, 0.0]), points)
    assert edge[5].min() == 1.0 and edge[0].max() == 0.0
    assert OCCUPANCY_SIDE == 6.0


def test_target_memory_is_the_last_seen_place_in_the_current_frame():
    reading = memory_readings(np.array([0.0, 0.0, np.pi / 2]), np.array([0.0, 2.5]), 10)
    np.testing.assert_allclose(reading, [1.0, 1.0, 0.0, 10 / LOST_STEPS], atol=1e-6)
    behind = memory_readings(np.array([1.0, 1.0, 0.0]), np.array([-1.5, 1.0]), 999)
    np.testing.assert_allclose(behind, [1.0, -1.0, 0.0, 1.0], atol=1e-6)


def test_obstacle_counts_drawn_per_episode_and_bad_values_refused():
    env = parallel_env(random_obstacles=(0, 3))
    counts = set()
    for seed in range(12):
        env.reset(seed=seed)
        counts.add(len(env.scene.obstacles))
    assert counts <= {0, 1, 2, 3} and len(counts) >= 3
    env.close()
    for bad in ((3, 1), (0, 9), -1, "2", (1, 2, 3)):
        with pytest.raises(ValueError, match="random_obstacles="):
            EnvConfig(random_obstacles=bad)
    for kwargs in ({"occupancy_grid": 2}, {"occupancy_grid": 33}, {"occupancy_grid": True}):
        with pytest.raises(ValueError, match="occupancy_grid="):
            EnvConfig(**kwargs)
    with pytest.raises(ValueError, match="needs the grounded state"):
        EnvConfig(observation="image", target_memory=True)


def test_a_tracker_view_round_trips_the_readings():
    env = parallel_env(occupancy_grid=8, target_memory=True, tracker_motion=True)
    view = TrackerView.of(env.observation_space("tracker"))
    assert view.readings() == {"tracker_motion": True, "occupancy_grid": 8, "target_memory": True}
    assert view.state_space() == env.observation_space("tracker")
    env.close()


def test_a_meta_policy_with_them_acts():
    from sb3_contrib import RecurrentPPO

    space = state_space(0, True, 8, True)
    model = RecurrentPPO(
        "MultiInputLstmPolicy",
        None,  # type: ignore[arg-type]
        n_steps=8,
        batch_size=8,
        policy_kwargs=meta_policy_kwargs("tracker", 0, True, 8, True),
        seed=0,
        _init_setup_model=False,
    )
    model.observation_space, model.action_space, model.n_envs = space, spaces.Discrete(7), 1
    model._setup_model()
    extractor = model.policy.features_extractor
    assert isinstance(extractor, PoseSequenceExtractor) and extractor.features_dim == 128 + 3 + 64 + 4
    env = parallel_env(occupancy_grid=8, target_memory=True, tracker_motion=True)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs["tracker"], deterministic=True)
    assert 0 <= int(action) < 7
    with th.no_grad():  # the grid reaches the features
        batch, _ = model.policy.obs_to_tensor(obs["tracker"])
        a = extractor(batch).clone()
        batch["occupancy"] = 1.0 - batch["occupancy"]
        assert not th.allclose(a, extractor(batch))
    env.close()
    with pytest.raises(ValueError, match="only the tracker"):
        meta_policy_kwargs("target", occupancy_grid=8)


@pytest.mark.parametrize("preset", ["clutter_quick", "clutter_paper"])
def test_the_clutter_presets_load_and_play_where_the_clutter_is(preset):
    config = MetaConfig.from_preset(preset)
    game = config.game
    assert (
        game.random_obstacles[0] < game.random_obstacles[1] and game.augment and game.augment_looks == "wide"
    )
    assert game.occupancy_grid == 12 and game.target_memory and game.tracker_motion
    assert game.scene == "simple_room"  # Urban City and Parking Lot are never trained on
    world = config.finetune_env_config()
    assert world.occupancy_grid == 12 and world.target_memory and world.obstacle_range == (0, 6)
    env = parallel_env(**{k: v for k, v in dataclasses.asdict(world).items() if k != "scripted"})
    assert {"occupancy", "target_memory", "motion"} <= set(env.observation_space("tracker").spaces)
    env.close()
