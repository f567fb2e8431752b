"""NanoTrack, the follow controller and the oracle box (issue 40): small rendered frames, a few steps."""

from __future__ import annotations

import os

import numpy as np
import pytest

from sb3_avt.baselines.box_controller import save_gains
from sb3_avt.baselines.follow_controller import FOLLOW, FollowController, load_follow_controller
from sb3_avt.baselines.nanotrack import WEIGHTS_ENV, default_weights_dir, resolve_weights_dir
from sb3_avt.baselines.tune_follow import check_tuning_seeds
from sb3_avt.baselines.two_stage import TwoStageTracker, TwoStageTrackers
from sb3_avt.envs import parallel_env
from sb3_avt.envs.constants import RHO_STAR

WEIGHTS = default_weights_dir()
needs_weights = pytest.mark.skipif(
    WEIGHTS is None and not os.environ.get(WEIGHTS_ENV),
    reason="NanoTrack weights absent: no ../shared/third_party/nanotrack and no $SB3_AVT_NANOTRACK",
)
SIZE = (120, 120)
CONTROLLER = FollowController(p_distance=2.0, p_angular=180.0, desired_height=0.375, desired_x=0.5)


# -- the follow controller ----------------------------------------------------------------------------
def _box(height_px: float, centre_x: float = 60.0) -> tuple[float, float, float, float]:
    width = height_px / 3.0
    return centre_x - width / 2.0, 60.0 - height_px / 2.0, width, height_px


def test_distance_is_read_from_the_box_height():
    assert CONTROLLER.distance(_box(45.0), SIZE) == pytest.approx(RHO_STAR)
    assert CONTROLLER.distance(_box(22.5), SIZE) == pytest.approx(2 * RHO_STAR)
    assert CONTROLLER.errors(_box(45.0), SIZE) == pytest.approx((0.0, 0.0))


@pytest.mark.parametrize(
    ("box", "expected"),
    [
        (_box(15.0), 0),  # small (7.5 m): approach
        (_box(90.0), 1),  # twice the set-point height (1.25 m): back off
        (_box(45.0), 6),  # at the set-point: hold
        (_box(45.0, centre_x=105.0), 5),  # right of centre: turn right
        (_box(45.0, centre_x=15.0), 4),  # left of centre: turn left
        (_box(30.0, centre_x=75.0), 3),  # a bit far and a bit right: forward + right
    ],
)
def test_controller_steers_towards_the_offset_and_keeps_the_distance(box, expected):
    assert CONTROLLER.action(box, SIZE) == expected


def test_lost_box_searches_toward_the_last_side_and_low_score_counts_as_lost():
    assert CONTROLLER.action(None, SIZE, last_x_err=0.3) == 5
    assert CONTROLLER.action(None, SIZE, last_x_err=-0.3) == 4
    strict = FollowController(lost_score=0.6)
    assert strict.is_lost(0.5) and not strict.is_lost(0.7) and not strict.is_lost(None)
    assert not CONTROLLER.is_lost(0.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"p_distance": -1.0}, "p_distance=-1.0 invalid; valid: a finite number >= 0"),
        ({"p_angular": float("nan")}, "p_angular=nan invalid"),
        ({"p_distance": True}, "p_distance=True invalid"),
        ({"desired_height": 0.0}, r"desired_height=0.0 invalid; valid: in \(0, 1\]"),
        ({"desired_x": 1.5}, r"desired_x=1.5 invalid; valid: in \[0, 1\]"),
        ({"lost_score": 2.0}, r"lost_score=2.0 invalid; valid: in \[0, 1\]"),
    ],
)
def test_controller_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FollowController(**kwargs)


def test_follow_gains_round_trip_and_missing_file(tmp_path):
    path = tmp_path / "follow.json"
    with pytest.raises(ValueError, match="no follow-controller gains file"):
        load_follow_controller(path)
    save_gains(path, FOLLOW, CONTROLLER, {}, {"command": "x"})
    assert load_follow_controller(path) == CONTROLLER
    save_gains(path := tmp_path / "other.json", "kcf", CONTROLLER)
    with pytest.raises(ValueError, match="has no 'follow' entry"):
        load_follow_controller(path)


def test_tuning_refuses_the_held_out_seeds():
    check_tuning_seeds(8_000_000, 5)
    with pytest.raises(ValueError, match="reach the held-out seeds 9000000"):
        check_tuning_seeds(8_999_998, 5)


# -- the weights folder ---------------------------------------------------------------------------------
def test_missing_weights_is_one_line_naming_the_folder_and_the_source(tmp_path, monkeypatch):
    monkeypatch.delenv(WEIGHTS_ENV, raising=False)
    with pytest.raises(ValueError) as info:
        resolve_weights_dir(tmp_path / "nowhere")
    message = str(info.value)
    assert "\n" not in message and str(tmp_path / "nowhere") in message
    assert "nanotrack_backbone_sim.onnx" in message and "SiamTrackers" in message and WEIGHTS_ENV in message
    monkeypatch.setenv(WEIGHTS_ENV, str(tmp_path))
    with pytest.raises(ValueError, match=f"folder {tmp_path} lacks"):
        TwoStageTracker("nanotrack", CONTROLLER)


def test_missing_weights_at_the_cli_exits_2(tmp_path, capsys):
    from sb3_avt.evaluate_baselines import main

    gains = tmp_path / "follow.json"
    save_gains(gains, FOLLOW, CONTROLLER)
    argv = ["--tracker", "nanotrack", "--controller", "follow", "--follow-gains", str(gains)]
    with pytest.raises(SystemExit) as info:
        main([*argv, "--nanotrack-weights", str(tmp_path / "none"), "--out", str(tmp_path)])
    assert info.value.code == 2 and "lacks nanotrack_backbone_sim.onnx" in capsys.readouterr().err


def test_unknown_two_stage_tracker():
    with pytest.raises(ValueError, match="unknown two-stage tracker 'dimp'; valid:"):
        TwoStageTracker("dimp")


# -- NanoTrack and the oracle on rendered frames -------------------------------------------------------
@pytest.fixture
def room():
    env = parallel_env(num_distractors=0, scripted=("target",), observation="image")
    yield env
    env.close()


def _pose(env, x: float, y: float) -> None:
    env.set_world_poses(np.array([[0.0, 0.0, 0.0], [x, y, 0.0]]))


@needs_weights
def test_nanotrack_follows_the_target_across_rendered_frames_with_a_high_score(room):
    room.reset(seed=0)
    tracker = TwoStageTracker("nanotrack", CONTROLLER)
    tracker.reset()
    _pose(room, 3.0, 0.0)
    tracker.observe_reset(room)
    first = tracker._initial
    tracker.act({"tracker": room.tracker_view()})  # initialises on the true box
    assert tracker.box == first and tracker.score is None
    for y in (0.1, 0.2, 0.3, 0.4):  # the target walks to the left of the image
        _pose(room, 3.0, y)
        action = tracker.act({"tracker": room.tracker_view()})["tracker"]
    true = room.target_box()
    assert tracker.box is not None and 0.5 < tracker.score <= 1.0
    assert abs((tracker.box[0] + tracker.box[2] / 2) - (true[0] + true[2] / 2)) < 5  # pixels
    assert action in (2, 4)  # the target is left of centre: turn left


def test_oracle_reads_the_true_box_every_step(room):
    room.reset(seed=0)
    tracker = TwoStageTracker("oracle", CONTROLLER)
    tracker.reset()
    tracker.set_initial_box((1, 1, 2, 2))
    with pytest.raises(RuntimeError, match="observe_reset"):
        tracker.act({"tracker": room.tracker_view()})
    tracker.reset()
    _pose(room, 2.5, 0.0)
    tracker.observe_reset(room)
    tracker.act({"tracker": room.tracker_view()})
    _pose(room, 4.5, -1.0)  # far and right: the oracle's box follows it, and the controller goes forward
    action = tracker.act({"tracker": room.tracker_view()})["tracker"]
    true = room.target_box()
    assert tracker.box == tuple(float(v) for v in true) and true[0] > 60 and action == 0
    _pose(room, -3.0, 0.0)  # behind the tracker: no box, search
    tracker.act({"tracker": room.tracker_view()})
    assert tracker.box is None and tracker.lost_steps == 1


def _play_a_few_steps(name: str, folder) -> str:
    """``evaluate_baselines`` with the follow controller: 2 episodes of 8 steps, then the report."""
    from sb3_avt.evaluate_baselines import main
    from sb3_avt.measure.results import load_results

    gains = folder / "follow.json"
    save_gains(gains, FOLLOW, CONTROLLER)
    common = ["--tracker", name, "--controller", "follow", "--follow-gains", str(gains), "--out", str(folder)]
    main(
        [
            *common,
            "--episodes",
            "2",
            "--max-steps",
            "8",
            "--settings",
            "nav-1",
            "--seed",
            "9000000",
            "--no-progress",
        ]
    )
    results, meta = load_results(folder / f"{name}_follow_nav.json")
    assert meta["method"] == name and meta["gains"] == CONTROLLER.to_dict()
    assert results["nav-1"].config["seed"] == 9_000_000 and len(results["nav-1"].records) == 2
    assert meta["timing"]["nav-1"]["cpu_seconds"] >= 0
    main(["--report", "--out", str(folder), "--follow-gains", str(gains)])
    return (folder / "README.md").read_text()


def test_oracle_plays_a_few_steps_end_to_end(tmp_path):
    readme = _play_a_few_steps("oracle", tmp_path)
    assert "oracle box + follow (ours; privileged" in readme and "Follow controller" in readme


@needs_weights
def test_nanotrack_plays_a_few_steps_end_to_end(tmp_path):
    assert "nanotrack + follow (ours)" in _play_a_few_steps("nanotrack", tmp_path)


def test_side_by_side_oracles_read_their_own_games():
    from sb3_avt.envs.config import EnvConfig
    from sb3_avt.evaluation.batched import evaluate_batched

    actor = TwoStageTrackers("oracle", CONTROLLER)
    config = EnvConfig(num_distractors=0, scripted=("target", "distractor"), observation="image", max_steps=6)
    records = evaluate_batched(actor, config, n_episodes=2, num_games=2, progress=False)
    assert len(records) == 2 and all(r.length == 6 for r in records)


def test_resolve_tracker_builds_the_follow_trackers_and_their_spec(tmp_path):
    import json

    from sb3_avt.evaluation.trackers import resolve_tracker, resolve_tracker_spec

    gains = tmp_path / "follow.json"
    with pytest.raises(ValueError, match="no follow-controller gains file"):
        resolve_tracker("oracle", follow_gains=gains)
    save_gains(gains, FOLLOW, CONTROLLER)
    oracle = resolve_tracker("oracle", follow_gains=gains)
    assert "privileged" in oracle.label and oracle.make(0).prototype.controller == CONTROLLER
    again = resolve_tracker_spec(json.loads(json.dumps(oracle.spec)))
    assert again.label == oracle.label and again.make(0).prototype.name == "oracle"
    with pytest.raises(ValueError, match="lacks nanotrack_backbone_sim.onnx"):
        resolve_tracker("nanotrack", follow_gains=gains, weights=tmp_path)


def test_tune_follow_entry_point_keeps_earlier_grids_and_refuses_held_out_seeds(tmp_path, capsys):
    from sb3_avt.baselines.tune_follow import main
    from sb3_avt.measure.results import GainsFile

    out = tmp_path / "follow.json"
    argv = [
        "--tracker",
        "oracle",
        "--episodes",
        "1",
        "--max-steps",
        "4",
        "--p-angular",
        "180",
        "--out",
        str(out),
    ]
    main([*argv, "--p-distance", "1", "--lost-score", "0"])
    main([*argv, "--p-distance", "2", "3", "--lost-score", "0"])
    entry = GainsFile.read(out).trackers[FOLLOW]
    assert (
        len(entry["grid"]) == 2 and len(entry["earlier_grids"]) == 1 and entry["seeds"] == "8000000..8000000"
    )
    assert load_follow_controller(out).p_distance in (2.0, 3.0)
    with pytest.raises(SystemExit) as info:
        main([*argv, "--seed", "9000000"])
    assert info.value.code == 2 and "held-out seeds" in capsys.readouterr().err
