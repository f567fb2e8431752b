"""Random obstacles in the training room (issue 12's layout gap): off by default, placed inside the
room every episode, avoided by spawns, seen by rays, range readings and the camera."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from sb3_avt.envs import EnvConfig
from sb3_avt.envs.constants import PLAYER_RADIUS, RANDOM_OBSTACLE_WALL_GAP
from sb3_avt.envs.tracking_env import TrackingParallelEnv


def test_off_by_default_the_room_is_empty():
    env = TrackingParallelEnv(EnvConfig())
    env.reset(seed=0)
    assert env.scene.obstacles == () and env.world._bank == []
    env.close()


@pytest.mark.parametrize("bad", [-1, 9, True, 2.0])
def test_bad_counts_are_refused(bad):
    with pytest.raises(
        ValueError, match=r"random_obstacles=.* invalid; valid: an int or a \(low, high\) range within 0..8"
    ):
        EnvConfig(random_obstacles=bad)


def test_each_episode_places_them_inside_the_room_and_players_spawn_free():
    env = TrackingParallelEnv(EnvConfig(random_obstacles=5, num_distractors=2))
    layouts = []
    for seed in range(6):
        env.reset(seed=seed)
        boxes = env.scene.obstacles
        assert len(boxes) == 5
        for b in boxes:
            assert abs(b.x) + b.hx <= env.scene.half_x - RANDOM_OBSTACLE_WALL_GAP + 1e-9
            assert abs(b.y) + b.hy <= env.scene.half_y - RANDOM_OBSTACLE_WALL_GAP + 1e-9
        for pose in env.poses:
            assert env.scene.is_free(pose[:2], clearance=PLAYER_RADIUS)
        layouts.append([(b.x, b.y) for b in boxes])
    assert len({tuple(map(tuple, np.round(layout, 3))) for layout in layouts}) == 6  # a new layout each time
    env.reset(seed=3)
    assert [(b.x, b.y) for b in env.scene.obstacles] == layouts[3]  # and the same for the same seed
    env.close()


def test_an_obstacle_hides_the_target_and_reads_in_the_ranges():
    env = TrackingParallelEnv(EnvConfig(random_obstacles=1, num_distractors=0, range_readings=4))
    env.reset(seed=1)
    world = env.world
    poses = np.array([[-3.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    world.place(poses, 2)
    rho, theta = np.array([0.0, 6.0]), np.array([0.0, 0.0])
    for k, body in enumerate(world._bank):  # park the bank: nothing between the two players
        pb.resetBasePositionAndOrientation(
            body, (0.0, 300.0 + k, -20.0), (0, 0, 0, 1), physicsClientId=world.client
        )
    assert world.visible(poses, rho, theta, 2)[1]
    body = world._bank[0]
    h = world._bank_sizes[0][2]
    pb.resetBasePositionAndOrientation(body, (0.0, 0.0, h / 2), (0, 0, 0, 1), physicsClientId=world.client)
    assert not world.visible(poses, rho, theta, 2)[1]  # the box stands between them
    ahead = world.ranges(poses[0], 4)[0]
    hx = world._bank_sizes[0][0]
    assert ahead == pytest.approx(1.0 - (3.0 - hx) / 5.0, abs=1e-3)
    env.close()


def test_the_stages_and_evaluate_pass_them_to_the_games(capsys):
    from sb3_avt.distill.config import DistillConfig
    from sb3_avt.evaluate import main as evaluate
    from sb3_avt.selfplay.config import MetaConfig

    assert DistillConfig.from_preset("cpu").game.env_config().random_obstacles == 0
    assert (
        DistillConfig.from_preset("cpu", ["game.random_obstacles=4"]).game.env_config().random_obstacles == 4
    )
    assert (
        MetaConfig.from_preset("paper", ["game.random_obstacles=2"]).game.env_config().random_obstacles == 2
    )
    with pytest.raises(ValueError, match="random_obstacles=12 invalid"):
        MetaConfig.from_preset("paper", ["game.random_obstacles=12"])
    with pytest.raises(SystemExit) as exit_info:
        evaluate(["--tracker", "follower", "--random-obstacles", "9"])
    assert exit_info.value.code == 2 and "--random-obstacles" in capsys.readouterr().err
    results = evaluate(
        ["--tracker", "follower", "--settings", "nav-1", "--episodes", "1", "--max-steps", "20"]
        + ["--random-obstacles", "3", "--no-progress"]
    )
    assert len(results["nav-1"].records) == 1
    assert results["nav-1"].config["env_kwargs"]["random_obstacles"] == 3
