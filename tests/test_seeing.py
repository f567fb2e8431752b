"""Issue 38, item 6: what a student looked at, beside the true target (``python -m sb3_avt.seeing``)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch as th

from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.models import make_student
from sb3_avt.distill.perception import PerceptionHead
from sb3_avt.envs.labels import DISTRACTOR, TARGET
from sb3_avt.envs.observations import TrackerView
from sb3_avt.evaluation.seeing import SeenEpisode, peak_on, record_seeing, verdict
from sb3_avt.measure.metrics import EpisodeRecord
from sb3_avt.measure.runner import evaluate
from sb3_avt.reporting.seeing_figure import seeing_table, snapshot_steps
from sb3_avt.seeing import main

th.set_num_threads(1)
RULES = ["--max-steps", "30"]


@pytest.fixture(scope="module")
def pool(tiny_pool):
    """The conftest's pool (teams, meta trackers) and a 64 px student, the latest tracker."""
    config = DistillConfig.from_preset("quick", ["game.image_size=64"])
    th.manual_seed(0)
    tiny_pool.add(
        "tracker", make_student(config, device="cpu"), 200, metrics={"student": True}, optimizer=False
    )
    return tiny_pool


def test_a_peak_counts_on_a_class_only_when_its_cell_holds_that_classes_pixels():
    labels = np.zeros((8, 8), np.uint8)
    labels[0:2, 6:8] = TARGET  # the top-right cell of a 2x2 map
    labels[6, 0] = DISTRACTOR  # one pixel in the bottom-left cell
    score = np.array([[0.1, 0.9], [0.2, 0.3]])
    assert peak_on(score, labels, TARGET) and not peak_on(score, labels, DISTRACTOR)
    assert peak_on(np.array([[0.1, 0.0], [0.5, 0.3]]), labels, DISTRACTOR)


def _episode(in_view: list[bool], on_target: list[bool], failure: str | None) -> SeenEpisode:
    T = len(in_view)
    labels = np.zeros((T, 4, 4), np.uint8)
    attention = np.zeros((T, 2, 2))
    for t, (v, o) in enumerate(zip(in_view, on_target, strict=True)):
        if v:
            labels[t, 0:2, 0:2] = TARGET
        attention[t, 0 if o else 1, 0 if o else 1] = 1.0
    record = EpisodeRecord(0.0, T, failure is None, failure, 0.0, 0, 0, 0)
    return SeenEpisode(
        "simple_room", "nav-0", 0, record, np.zeros((T, 4, 4, 3), np.uint8), labels, attention, None
    )


def test_a_failure_is_of_seeing_when_the_map_was_elsewhere_while_the_target_was_in_view():
    looked = _episode([True] * 6 + [False] * 2, [True] * 4 + [False] * 4, "lost")
    missed = _episode([True] * 6 + [False] * 2, [True] * 2 + [False] * 6, "lost")
    assert looked.seeing_share == pytest.approx(4 / 6) and verdict(looked) == "steering"
    assert missed.seeing_share == pytest.approx(2 / 6) and verdict(missed) == "seeing"
    assert verdict(_episode([True, True], [False, False], None)) == "success"
    assert snapshot_steps(looked, 4) == [0, 2, 3, 5]  # the last drawn step: the target's last in view
    table = seeing_table([("room nav-0", [looked, missed])])
    assert "| room nav-0 | 2 | 0.00 | 0.75 | 0.50 | 0.00 | 1 / 1 |" in table


def test_recording_replays_the_evaluated_episodes_and_aligns_maps_with_frames(pool):
    entry = pool.entries("tracker")[-1]
    policy = pool.load_policy(entry)
    kwargs = {**TrackerView.of(policy.observation_space).env_kwargs(), "max_steps": 30}
    head = PerceptionHead(policy.lstm_actor.conv_lstm_channels)
    episodes = record_seeing(policy, "simple_room", "nav-1", [7, 8], kwargs, head)
    evaluated = evaluate(policy, "nav-1", n_episodes=2, seed=7, env_kwargs=kwargs, progress=False)
    for seen, record in zip(episodes, evaluated.records, strict=True):
        assert (seen.record.length, seen.record.failure) == (record.length, record.failure)
        assert seen.record.episode_return == pytest.approx(record.episode_return)
        T = record.length
        assert seen.frames.shape == (T, 64, 64, 3) and seen.labels.shape == (T, 64, 64)
        side = policy.lstm_actor.map_side
        assert seen.attention.shape == seen.target_map.shape == (T, side, side)
        assert ((seen.attention >= 0) & (seen.attention <= 1)).all()
        assert seen.in_view.any()  # the target starts in view


def test_the_stage_writes_pictures_scores_and_a_table(pool, tmp_path):
    head_path = tmp_path / "perception_head.pt"
    channels = pool.load_policy(pool.entries("tracker")[-1]).lstm_actor.conv_lstm_channels
    th.save({"head": PerceptionHead(channels).state_dict(), "optimizer": {}}, head_path)
    out = tmp_path / "out"
    result = main(
        [
            "--zoo",
            str(pool.root),
            "--opponents",
            str(pool.root),
            "--head",
            str(head_path),
            "--out",
            str(out),
            "--columns",
            "augmented:nav-0",
            "simple_room:meta-1",
            "--episodes",
            "2",
            "--pictures",
            "1",
            "--seed",
            "9000000",
            *RULES,
        ]
    )
    assert sorted(p.name for p in out.iterdir()) == [
        "seeing.json",
        "seeing.md",
        "seeing_augmented_nav-0.png",
        "seeing_simple_room_meta-1.png",
    ]
    saved = json.loads((out / "seeing.json").read_text())
    assert [e["seed"] for e in saved["episodes"]] == [9000000, 9000001] * 2
    assert saved["head"] == head_path.as_posix() and len(result["episodes"]) == 4
    assert "| augmented nav-0 | 2 |" in (out / "seeing.md").read_text()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--columns", "moon:nav-0"], "--columns 'moon:nav-0' invalid"),
        (["--columns", "urban:nav-9"], "nav-9"),
        (["--head", "/nonexistent/head.pt"], "no such file"),
    ],
)
def test_bad_arguments_get_one_line_before_any_episode(pool, tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exit_info:
        main(["--zoo", str(pool.root), "--out", str(tmp_path / "o"), *args])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
