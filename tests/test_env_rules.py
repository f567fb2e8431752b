"""The game's rules: reward, collisions, smoothing filter, lost rule, visibility with occlusion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sb3_avt.envs import parallel_env
from sb3_avt.envs.constants import ACTION_TABLE, DT, LOST_STEPS, SMOOTHING_ALPHA
from sb3_avt.envs.geometry import game_rewards, tracking_distance

NOOP = 6


def _env(n: int, **kwargs):
    env = parallel_env(num_distractors=n, **kwargs)
    env.reset(seed=0)
    return env


def _noop(env):
    return env.step({a: NOOP for a in env.agents})


def test_worked_example_rewards_and_signs():
    env = _env(1)
    # Tracker at the origin facing +x; target 3.0 m ahead, 9 degrees to the left.
    theta = math.radians(9.0)
    # Distractor where d = 1.5: 2.5 m away at 67.5 degrees to the right (|theta| / 45 = 1.5).
    phi = math.radians(-67.5)
    env.set_world_poses(
        np.array(
            [
                [0.0, 0.0, 0.0],
                [3.0 * math.cos(theta), 3.0 * math.sin(theta), 1.0],
                [2.5 * math.cos(phi), 2.5 * math.sin(phi), 0.0],
            ]
        )
    )
    _, rewards, *_ = _noop(env)
    assert rewards["tracker"] == pytest.approx(0.6)
    assert rewards["target"] == pytest.approx(-0.6)
    assert rewards["distractor_0"] == pytest.approx(-2.1)
    env.close()


def test_reward_falls_as_target_leaves_expected_pose():
    d_near = tracking_distance(np.array([2.5]), np.array([0.0]))
    d_far = tracking_distance(np.array([4.0]), np.array([0.3]))
    assert d_near[0] == 0.0 and d_far[0] > 0.0
    r = game_rewards(np.array([0.0, 0.4, 1.5]), np.array([True, False, True]), -1.0)
    np.testing.assert_allclose(r, [0.6 - 1.0, -0.6, -2.1 - 1.0])


def test_collision_between_players_is_a_real_contact_and_costs_one():
    env = _env(1)
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0], [2.5, 0.3, 0.0]]))
    _, rewards, _, _, infos = _noop(env)
    assert infos["target"]["collision"] and infos["distractor_0"]["collision"]
    assert not infos["tracker"]["collision"]
    assert rewards["tracker"] == pytest.approx(1.0)
    assert rewards["target"] == pytest.approx(-1.0 - 1.0)
    # 0.55 m apart: cylinders of radius 0.25 do not touch.
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0], [2.5, 0.55, 0.0]]))
    _, rewards, _, _, infos = _noop(env)
    assert not infos["target"]["collision"] and rewards["target"] == pytest.approx(-1.0)
    env.close()


def test_walking_into_a_wall_is_blocked_and_penalised():
    env = _env(0)
    half = env.scene.half_x
    start = np.array([[half - 0.3, 0.0, 0.0], [half - 2.8, 0.0, math.pi]])
    env.set_world_poses(start)
    hits = 0
    for _ in range(10):
        _, rewards, _, _, infos = env.step({"tracker": 0, "target": NOOP})
        hits += infos["tracker"]["collision"]
    assert hits > 0
    assert env.world_poses()[0, 0] < half - 0.2
    env.close()


@pytest.mark.parametrize("rule", ["contact", "players"])
def test_the_collision_rule_decides_which_contacts_cost_a_point(rule):
    """``collision="players"`` (issue 14): a wall still stops the tracker but costs nothing; two
    players touching cost one each under either rule. ``info["collision"]`` is the contact itself."""
    env = _env(1, collision=rule)
    half = env.scene.half_x
    # Tracker pressed against the +x wall facing it, target 2.5 m behind it; distractor far away.
    env.set_world_poses(np.array([[half - 0.24, 0.0, 0.0], [half - 2.74, 0.0, 0.0], [0.0, -3.0, 0.0]]))
    _, rewards, _, _, infos = env.step({a: 0 for a in env.agents})  # everyone forward
    assert infos["tracker"]["collision"]
    no_penalty = game_rewards(env._d, np.zeros(len(env._d), dtype=bool), -1.0)[0]
    expected = no_penalty - 1.0 if rule == "contact" else no_penalty
    assert rewards["tracker"] == pytest.approx(expected)
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0], [2.5, 0.3, 0.0]]))
    _, rewards, _, _, infos = _noop(env)
    no_penalty = game_rewards(env._d, np.zeros(len(env._d), dtype=bool), -1.0)[1]
    assert infos["target"]["collision"] and rewards["target"] == pytest.approx(no_penalty - 1.0)
    env.close()
    with pytest.raises(ValueError, match=r"unknown collision rule 'walls'; valid: \['contact', 'players'\]"):
        parallel_env(collision="walls")


@pytest.mark.parametrize("rule", ["contact", "players"])
def test_player_contact_penalty_prices_touching_a_player_only(rule):
    """``player_contact_penalty`` (issue 14): two players touching cost it each, under either
    rule; a wall contact keeps costing 1 under ``"contact"`` and nothing under ``"players"``."""
    env = _env(1, collision=rule, player_contact_penalty=-3.0)
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0], [2.5, 0.3, 0.0]]))
    _, rewards, _, _, infos = _noop(env)
    no_penalty = game_rewards(env._d, np.zeros(len(env._d), dtype=bool), -1.0)
    assert infos["target"]["collision"] and infos["distractor_0"]["collision"]
    assert rewards["target"] == pytest.approx(no_penalty[1] - 3.0)
    assert rewards["distractor_0"] == pytest.approx(no_penalty[2] - 3.0)
    assert rewards["tracker"] == pytest.approx(no_penalty[0])
    half = env.scene.half_x
    env.set_world_poses(np.array([[half - 0.24, 0.0, 0.0], [half - 2.74, 0.0, 0.0], [0.0, -3.0, 0.0]]))
    _, rewards, _, _, infos = env.step({a: 0 for a in env.agents})  # the tracker into the wall
    no_penalty = game_rewards(env._d, np.zeros(len(env._d), dtype=bool), -1.0)[0]
    assert infos["tracker"]["collision"]
    assert rewards["tracker"] == pytest.approx(no_penalty - 1.0 if rule == "contact" else no_penalty)
    env.close()
    for bad in (0.5, float("nan"), "high", True):
        with pytest.raises(
            ValueError, match=r"player_contact_penalty=.* invalid; valid: a number in -100\.\.0"
        ):
            parallel_env(player_contact_penalty=bad)


def test_smoothing_filter_and_speed_scale():
    env = _env(0)
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0]]))
    scale = env._scales[0, 0]
    v, x = 0.0, 0.0
    for _ in range(4):
        env.step({"tracker": 0, "target": NOOP})
        v = SMOOTHING_ALPHA * v + (1 - SMOOTHING_ALPHA) * ACTION_TABLE[0, 0] * scale
        x += v * DT
        assert env.world_poses()[0, 0] == pytest.approx(x, abs=1e-9)
    # Turning: yaw follows the filtered angular speed, the angular scale is separate.
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0]]))
    yaw0 = env.world_poses()[0, 2]
    env.step({"tracker": 4, "target": NOOP})
    w = (1 - SMOOTHING_ALPHA) * ACTION_TABLE[4, 1] * env._scales[0, 1] + SMOOTHING_ALPHA * 0.0
    assert env.world_poses()[0, 2] - yaw0 == pytest.approx(w * DT, abs=1e-9)
    env.close()


def test_speed_scales_are_within_spec_ranges():
    env = parallel_env(num_distractors=4)
    for s in range(20):
        env.reset(seed=s)
        assert np.all((env._scales[:, 0] >= 0.8) & (env._scales[:, 0] <= 1.2))
        assert np.all((env._scales[:, 1] >= 0.7) & (env._scales[:, 1] <= 1.2))
    env.close()


def test_lost_rule_terminates_after_fifty_unseen_steps():
    env = _env(0)
    behind = np.array([[0.0, 0.0, 0.0], [-2.5, 0.0, 0.0]])
    env.set_world_poses(behind)
    for k in range(1, LOST_STEPS):
        _, _, term, trunc, infos = _noop(env)
        assert infos["tracker"]["lost_steps"] == k and not term["tracker"] and not trunc["tracker"]
    _, _, term, _, infos = _noop(env)
    assert term["tracker"] and term["target"] and env.agents == []
    assert not infos["tracker"]["target_visible"]


def test_lost_counter_resets_when_target_seen_again():
    env = _env(0)
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [-2.5, 0.0, 0.0]]))
    for _ in range(LOST_STEPS - 1):
        _noop(env)
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0]]))
    _, _, term, _, infos = _noop(env)
    assert infos["tracker"]["lost_steps"] == 0 and not term["tracker"]
    env.close()


def test_truncation_at_max_steps():
    env = parallel_env(num_distractors=0, max_steps=5)
    env.reset(seed=0)
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0]]))
    for _ in range(5):
        _, _, term, trunc, _ = _noop(env)
    assert trunc["tracker"] and not term["tracker"] and env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"tracker": NOOP})


def test_occluded_target_is_not_visible():
    env = _env(1)
    # A distractor stands on the line of sight, between tracker and target.
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 0.0, 0.0]]))
    _, _, _, _, infos = _noop(env)
    assert not infos["tracker"]["target_visible"]
    assert infos["tracker"]["distractors_in_view"] == 1
    # Stepping aside reveals the target.
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 1.2, 0.0]]))
    _, _, _, _, infos = _noop(env)
    assert infos["tracker"]["target_visible"]
    env.close()


def test_a_player_against_the_camera_fills_the_view():
    env = _env(1)
    # Bodies touching (0.5 m): the camera, 0.3 m ahead of the tracker's centre, is inside the target.
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [3.0, 0.0, 0.0]]))
    assert env.visible.tolist() == [False, True, False]
    # A distractor pressed against the camera hides a target that would otherwise be in view.
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.5, 0.0, 0.0]]))
    assert env.visible.tolist() == [False, False, True]
    # Touching from behind holds no camera: the target behind is out of the cone, as before.
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [-0.5, 0.0, 0.0], [3.0, 0.0, 0.0]]))
    assert env.visible.tolist() == [False, False, True]
    env.close()


def test_cone_and_range_limit_visibility():
    env = _env(0)
    for (x, y), seen in [((2.5, 0.0), True), ((2.0, 2.2), False), ((6.5, 0.0), True), ((2.0, -2.2), False)]:
        env.set_world_poses(np.array([[-2.0, 0.0, 0.0], [x - 2.0, y, 0.0]]))
        assert env.visible[1] == seen, (x, y)
    env.close()
    room = parallel_env(scene="urban", num_distractors=0)
    room.reset(seed=0)
    room.set_world_poses(np.array([[-11.0, 0.0, 0.0], [-3.5, 0.0, 0.0]]))  # 7.5 m: beyond the range
    assert not room.visible[1]
    room.close()


def test_obstacle_occludes_in_urban_scene():
    env = parallel_env(scene="urban", num_distractors=0)
    env.reset(seed=0)
    # The kiosk at the origin (1.2 m half-width, 3 m tall) hides a target right behind it.
    env.set_world_poses(np.array([[-3.0, 0.0, 0.0], [2.0, 0.0, 0.0]]))
    assert not env.visible[1]
    env.set_world_poses(np.array([[-3.0, 3.0, 0.0], [2.0, 3.0, 0.0]]))
    assert env.visible[1]
    env.close()


def test_mislead_flag_when_a_distractor_holds_the_expected_pose():
    env = _env(1)
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [-3.0, 0.0, 0.0], [2.5, 0.0, 0.0]]))
    _, _, _, _, infos = _noop(env)
    assert infos["tracker"]["mislead"] and not infos["tracker"]["target_visible"]
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0], [-3.0, 0.0, 0.0]]))
    _, _, _, _, infos = _noop(env)
    assert not infos["tracker"]["mislead"]
    env.close()


def test_pixel_visibility_follows_the_image():
    """The "pixels" rule counts what the camera shows; the "rays" rule tests the players' axes; the
    "cone" rule (the SPEC's) only the angle and the distance."""
    cases = {  # tracker, target, distractor: (rays, pixels, cone) verdict on the target
        "clear": ([[-3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [3.0, 3.0, 0.0]], (True, True, True)),
        "right behind a distractor": (
            [[-3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [-1.5, 0.0, 0.0]],
            (False, False, True),
        ),
        # 0.2 m aside: the distractor covers the target's axis, not its left side.
        "half hidden": ([[-3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [-1.5, 0.2, 0.0]], (False, True, True)),
        "distractor on the camera": (
            [[-3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [-2.5, 0.0, 0.0]],
            (False, False, True),
        ),
        "beyond the range": (
            [[-4.5, -4.5, math.pi / 4], [0.6, 0.6, 0.0], [3.0, -3.0, 0.0]],
            (False, False, False),
        ),
        "beside the cone": ([[-3.0, 0.0, 0.0], [-1.0, 2.5, 0.0], [3.0, 3.0, 0.0]], (False, False, False)),
    }
    for k, rule in enumerate(("rays", "pixels", "cone")):
        env = _env(1, scripted=("target", "distractor"), visibility=rule, renderer="tiny")
        for name, (poses, verdicts) in cases.items():
            env.set_world_poses(np.array(poses))
            assert env.visible[1] == verdicts[k], (rule, name)
            assert env.tracker_status()["target_visible"] == verdicts[k]
        env.close()
    with pytest.raises(ValueError, match="unknown visibility rule 'eyes'"):
        parallel_env(visibility="eyes")


def test_every_rule_starts_from_the_same_layouts():
    envs = [_env(2, scripted=("target", "distractor"), visibility=v) for v in ("rays", "pixels", "cone")]
    for seed in range(3):
        first, *others = (env.reset(seed=seed) and env.world_poses() for env in envs)
        for poses in others:
            np.testing.assert_array_equal(first, poses)
    for env in envs:
        env.close()


def test_pixel_rule_image_is_the_render_it_measured():
    env = _env(
        1, scripted=("target", "distractor"), visibility="pixels", observation="image", renderer="tiny"
    )
    obs, *_ = env.step({"tracker": NOOP})
    np.testing.assert_array_equal(obs["tracker"], env.world.render(env.world_poses()[0]))
    env.close()


def test_the_diagnostic_views_are_the_steps_physics_and_reward_terms():
    """``num_players``, ``collided``, ``velocities``, ``distances`` and ``tracking_errors`` are what
    the step used (results/teacher_levers' scripts read them), and copies the caller cannot change."""
    env = _env(2)
    half = env.scene.half_x
    env.set_world_poses(
        np.array([[half - 0.3, 0.0, 0.0], [half - 2.8, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, -2.0, 0.0]])
    )
    assert env.num_players == 4
    for _ in range(10):
        _, rewards, _, _, infos = env.step({a: 0 if a == "tracker" else NOOP for a in env.agents})
        poses = env.world_poses()
        rho = np.hypot(*(poses[:, :2] - poses[0, :2]).T)
        np.testing.assert_allclose(env.distances, rho)
        collided = env.collided
        assert collided.shape == (4,) and bool(collided[0]) == bool(infos["tracker"]["collision"])
        expected = 1.0 - env.tracking_errors[1] - float(collided[0])
        assert rewards["tracker"] == pytest.approx(expected)
    assert env.collided[0]  # it walked into the wall
    assert env.velocities.shape == (4, 2) and env.velocities[0, 0] > 0  # still commanding forward
    view = env.collided
    view[:] = False
    assert env.collided[0]
    env.close()
