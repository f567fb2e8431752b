"""Two-stage baselines: the box controller's maths, the true first box, the OpenCV tracker actor."""

from __future__ import annotations

import ctypes
import json
import math

import numpy as np
import pytest

from sb3_avt.baselines import BoxController, TwoStageTracker, load_gains, nearest_action, save_gains
from sb3_avt.baselines.tune import calibrate_set_point, tune_gains
from sb3_avt.baselines.tune import main as tune_main
from sb3_avt.envs import parallel_env
from sb3_avt.envs.constants import ACTION_TABLE_DEG
from sb3_avt.measure.results import GainsFile, VideoIndex
from sb3_avt.measure.runner import evaluate

SIZE = (120, 120)
FORWARD, BACKWARD, FORWARD_LEFT, FORWARD_RIGHT, LEFT, RIGHT, NOOP = range(7)


def box_at(cx: float, area: float, aspect: float = 4.0) -> tuple[float, float, float, float]:
    """A box of ``area`` (fraction of the 120x120 image), ``h = aspect * w``, centred at ``cx`` px."""
    w = math.sqrt(area * SIZE[0] * SIZE[1] / aspect)
    return cx - w / 2.0, 40.0, w, aspect * w


# -- nearest action ------------------------------------------------------------------------------
@pytest.mark.parametrize("action", range(7))
def test_each_table_entry_is_its_own_nearest_action(action):
    assert nearest_action(*ACTION_TABLE_DEG[action]) == action


@pytest.mark.parametrize(
    ("linear", "angular", "expected"),
    [
        (1.4, 0.0, FORWARD),  # scaled (0.7, 0): 0.09 to forward, 0.237 to forward-left
        (0.4, 0.0, NOOP),  # (0.2, 0): 0.04 to no-op, 0.64 to forward
        (0.6, 25.0, FORWARD_LEFT),  # (0.3, 0.556): 0.0525 to forward-left, 0.287 to left
        (0.6, -25.0, FORWARD_RIGHT),
        (0.0, -30.0, RIGHT),  # (0, -0.667): 0.111 to right, 0.444 to no-op
        (-1.5, 10.0, BACKWARD),
        (50.0, 0.0, FORWARD),  # saturates
    ],
)
def test_nearest_action_by_hand(linear, angular, expected):
    assert nearest_action(linear, angular) == expected


def test_nearest_action_matches_brute_force():
    rng = np.random.default_rng(0)
    for v, w in rng.uniform([-3.0, -60.0], [3.0, 60.0], size=(200, 2)):
        d = [((v - a) / 2.0) ** 2 + ((w - b) / 45.0) ** 2 for a, b in ACTION_TABLE_DEG]
        assert nearest_action(v, w) == int(np.argmin(d))


# -- controller ------------------------------------------------------------------------------------
def test_errors_and_speeds_follow_the_paper_formula():
    c = BoxController(p_linear=2.0, p_angular=60.0, desired_area=0.05, desired_x=0.5)
    s_err, x_err = c.errors(box_at(90.0, 0.1), SIZE)
    assert s_err == pytest.approx(1.0)  # twice the desired area
    assert x_err == pytest.approx(0.5)  # halfway to the right edge
    v, w = c.speeds(box_at(90.0, 0.1), SIZE)
    assert (v, w) == (pytest.approx(-2.0), pytest.approx(-30.0))


def test_box_bigger_than_desired_backs_off_and_smaller_moves_forward():
    c = BoxController(p_linear=4.0, p_angular=90.0, desired_area=0.04)
    assert c.speeds(box_at(60.0, 0.08), SIZE)[0] < 0
    assert c.action(box_at(60.0, 0.08), SIZE) == BACKWARD
    assert c.action(box_at(60.0, 0.01), SIZE) == FORWARD
    assert c.action(box_at(60.0, 0.04), SIZE) == NOOP


def test_box_to_the_right_turns_right_and_to_the_left_turns_left():
    c = BoxController(p_linear=0.0, p_angular=90.0, desired_area=0.04)
    right, left = c.action(box_at(110.0, 0.04), SIZE), c.action(box_at(10.0, 0.04), SIZE)
    assert ACTION_TABLE_DEG[right, 1] < 0 and ACTION_TABLE_DEG[left, 1] > 0  # table: + is left
    assert (right, left) == (RIGHT, LEFT)
    # Far and to the right: forward and right together.
    c = BoxController(p_linear=2.0, p_angular=45.0, desired_area=0.04)
    assert c.action(box_at(85.0, 0.02), SIZE) == FORWARD_RIGHT


def test_lost_box_turns_toward_the_last_side():
    c = BoxController()
    assert c.action(None, SIZE, last_x_err=0.3) == RIGHT
    assert c.action(None, SIZE, last_x_err=-0.3) == LEFT
    assert c.action(None, SIZE) == LEFT


@pytest.mark.parametrize(
    "kwargs", [{"p_linear": -1.0}, {"p_angular": float("nan")}, {"desired_area": 0.0}, {"desired_x": 1.5}]
)
def test_controller_rejects_bad_values(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        BoxController(**kwargs)


def test_gains_round_trip(tmp_path):
    path = tmp_path / "gains.json"
    with pytest.raises(ValueError, match="tune"):
        load_gains(path, "csrt")
    c = BoxController(p_linear=1.0, p_angular=45.0, desired_area=0.03, desired_x=0.49)
    save_gains(path, "csrt", c, info={"note": "x"})
    save_gains(path, "kcf", BoxController(), {"detect_thresh": 0.15})
    assert load_gains(path, "csrt") == (c, {})
    assert load_gains(path, "kcf")[1] == {"detect_thresh": 0.15}
    assert GainsFile.read(path).trackers["csrt"]["note"] == "x"  # the schema's gains file
    assert json.loads(path.read_text())["kind"] == "gains"
    with pytest.raises(ValueError, match="no gains for 'mil'"):
        load_gains(path, "mil")


# -- the true first box --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def room():
    env = parallel_env(num_distractors=0, scripted=("target",), observation="image")
    env.reset(seed=0)
    yield env
    env.close()


def place(env, x: float, y: float) -> None:
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [x, y, 0.0]]))


def test_target_box_in_front_is_around_the_image_centre(room):
    place(room, 2.5, 0.0)
    x, y, w, h = room.target_box()
    assert abs(x + w / 2 - 60) <= 3 and 0 < y < 60 < y + h
    assert h > 2 * w  # a standing figure


def test_target_box_side_and_absence(room):
    place(room, 2.5, 1.0)  # to the tracker's left
    x, _, w, _ = room.target_box()
    assert x + w / 2 < 40
    place(room, -2.5, 0.0)  # behind
    assert room.target_box() is None


def test_calibrated_set_point_is_plausible():
    area, centre = calibrate_set_point()
    assert 0.01 < area < 0.1 and centre == pytest.approx(0.5, abs=0.03)


# -- the actor -------------------------------------------------------------------------------------
def test_bad_tracker_name_or_parameter_is_a_value_error():
    with pytest.raises(ValueError, match=r"'goturn'.*\['csrt', 'kcf', 'mil', 'nanotrack', 'oracle'\]"):
        TwoStageTracker("goturn")
    with pytest.raises(ValueError, match="unknown kcf parameter 'threshold'"):
        TwoStageTracker("kcf", params={"threshold": 0.1})


def test_act_needs_the_first_box_and_an_image(room):
    tracker = TwoStageTracker("kcf")
    tracker.reset(["tracker"])
    image = room.tracker_view()
    with pytest.raises(RuntimeError, match="observe_reset"):
        tracker.act({"tracker": image})
    tracker.set_initial_box((50, 40, 10, 40))
    with pytest.raises(TypeError, match="image"):
        tracker.act({"tracker": {"poses": np.zeros((6, 5))}})


def test_no_first_box_means_searching_all_episode(room):
    tracker = TwoStageTracker("csrt")
    tracker.reset(["tracker"])
    tracker.set_initial_box(None)
    actions = [tracker.act({"tracker": room.tracker_view()})["tracker"] for _ in range(3)]
    assert actions == [LEFT] * 3 and tracker.box is None and tracker.lost_steps == 3


def test_csrt_keeps_the_target_for_a_short_nav0_episode():
    area, centre = calibrate_set_point()
    tracker = TwoStageTracker("csrt", BoxController(0.0, 90.0, area, centre))
    result = evaluate(
        tracker,
        "nav-0",
        n_episodes=1,
        seed=7,
        env_kwargs={"observation": "image", "max_steps": 30},
        progress=False,
    )
    assert result.records[0].length == 30
    assert tracker.box is not None and tracker.lost_steps == 0
    again = evaluate(
        TwoStageTracker("csrt", BoxController(0.0, 90.0, area, centre)),
        "nav-0",
        n_episodes=1,
        seed=7,
        env_kwargs={"observation": "image", "max_steps": 30},
        progress=False,
    )
    assert again.records == result.records  # deterministic


def test_mil_episode_replays_whatever_ran_before():
    """MIL samples from C's rand(); each episode reseeds it, so a replay matches whatever ran before."""
    from sb3_avt.measure.runner import replay_episode

    env_kwargs = {"observation": "image", "max_steps": 40}
    result = evaluate(
        TwoStageTracker("mil"), "nav-1", n_episodes=2, seed=3, env_kwargs=env_kwargs, progress=False
    )
    ctypes.CDLL(None).srand(12345)  # whatever state the generator is left in
    replayed = replay_episode(TwoStageTracker("mil"), "nav-1", 4, lambda env: None, env_kwargs=env_kwargs)
    assert replayed == result.records[1]


# -- tuning ----------------------------------------------------------------------------------------
def test_tune_grid_and_entry_point(tmp_path):
    out = tune_gains("kcf", [0.0, 1.0], [90.0], episodes=1, max_steps=5, set_point=(0.04, 0.5))
    assert len(out["grid"]) == 2 and out["controller"].p_linear in (0.0, 1.0)
    path = tmp_path / "gains.json"
    tune_main(
        ["--tracker", "kcf", "--episodes", "1", "--max-steps", "5", "--p-linear", "0", "--p-angular", "90"]
        + ["--params", '{"detect_thresh": 0.15}', "--out", str(path)]
    )
    controller, params = load_gains(path, "kcf")
    assert (controller.p_linear, controller.p_angular, params) == (0.0, 90.0, {"detect_thresh": 0.15})
    with pytest.raises(ValueError, match="unknown passive tracker"):
        tune_gains("dimp", [0.0], [90.0], episodes=1, max_steps=5, set_point=(0.04, 0.5))


# -- evaluation entry point ---------------------------------------------------------------------------
def test_evaluate_baselines_entry_point(tmp_path):
    from sb3_avt.evaluate_baselines import main
    from sb3_avt.measure.results import load_results

    gains = tmp_path / "gains.json"
    save_gains(gains, "kcf", BoxController(0.0, 90.0, 0.04, 0.5), {"detect_thresh": 0.15})
    common = ["--tracker", "kcf", "--episodes", "1", "--max-steps", "5", "--gains", str(gains)]
    main([*common, "--settings", "nav-0", "--out", str(tmp_path), "--no-progress"])
    main([*common, "--settings", "nav-1", "--out", str(tmp_path), "--no-progress"])  # merged into the file
    main([*common, "--suite", "transfer", "--out", str(tmp_path), "--no-progress"])
    nav, meta = load_results(tmp_path / "kcf_nav.json")
    assert list(nav) == ["nav-0", "nav-1"] and len(meta["commands"]) == 2
    assert meta["params"] == {"detect_thresh": 0.15} and nav["nav-1"].config["num_distractors"] == 1
    transfer, _ = load_results(tmp_path / "kcf_transfer.json")
    assert list(transfer) == ["urban/nav-4", "parking/nav-2"]
    assert transfer["urban/nav-4"].config["env_kwargs"]["scene"] == "urban"
    main(["--report", "--out", str(tmp_path), "--gains", str(gains)])
    readme = (tmp_path / "README.md").read_text()
    assert "urban/nav-4" in readme and "ATOM" in readme and "detect_thresh" in readme
    with pytest.raises(SystemExit):
        main(["--tracker", "kcf", "--gains", str(tmp_path / "missing.json"), "--out", str(tmp_path)])
    # Videos of the stored failures, replayed with the recorded gains and env arguments.
    videos = tmp_path / "videos"
    main(
        [
            *common,
            "--settings",
            "nav-0",
            "nav-1",
            "--out",
            str(tmp_path),
            "--videos",
            str(videos),
            "--videos-only",
        ]
    )
    index = VideoIndex.read(videos / "kcf" / "simple_room" / "index.json").settings
    assert set(index) == {"nav-0", "nav-1"} and all(e["reproduced"] for v in index.values() for e in v)
    with pytest.raises(SystemExit):
        main([*common, "--out", str(tmp_path), "--videos-only"])  # needs --videos


def test_two_stage_trackers_in_games_side_by_side_start_on_each_games_true_box():
    from sb3_avt.baselines.two_stage import TwoStageTrackers
    from sb3_avt.envs.config import EnvConfig
    from sb3_avt.evaluation.batched import evaluate_batched

    actor = TwoStageTrackers("kcf")
    firsts: list[tuple] = []
    observe = actor.observe_game_reset

    def spy(agents, game):
        observe(agents, game)
        firsts.append((agents[0], game.target_box()))

    actor.observe_game_reset = spy  # type: ignore[method-assign]
    config = EnvConfig(
        num_distractors=1, scripted=("target", "distractor"), observation="image", max_steps=15
    )
    records = evaluate_batched(actor, config, n_episodes=4, num_games=2, progress=False)
    assert len(records) == 4 and all(1 <= r.length <= 15 for r in records)
    assert len(firsts) >= 4 and {a for a, _ in firsts} == {"game0", "game1"}
    with pytest.raises(RuntimeError, match="before reset"):
        actor.act({"game9": np.zeros((120, 120, 3), np.uint8)})
    # the first act starts the passive tracker on exactly the box it was handed
    one = TwoStageTrackers("kcf")
    one.reset(["a"])
    one.trackers["a"].set_initial_box((50.0, 40.0, 12.0, 30.0))
    rng = np.random.default_rng(0)
    one.act({"a": rng.integers(0, 255, (120, 120, 3), dtype=np.uint8)})
    assert one.trackers["a"].box == (50.0, 40.0, 12.0, 30.0)
