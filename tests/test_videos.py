"""Failure videos: the replayed episode is the evaluated one, files are written, mismatches are flagged."""

from __future__ import annotations

import imageio.v2 as imageio
import numpy as np
import pytest

from sb3_avt.evaluate import main
from sb3_avt.evaluation.videos import map_frame, pick_failures, write_failure_videos
from sb3_avt.measure.metrics import EpisodeRecord
from sb3_avt.measure.results import VideoIndex
from sb3_avt.measure.runner import evaluate, replay_episode

ENV = {"max_steps": 70, "renderer": "tiny", "image_size": 64}


def spin(obs):
    return 4  # turn left forever: loses the target, never random


def test_replay_is_the_evaluated_episode():
    result = evaluate(spin, "nav-2", n_episodes=3, seed=5, env_kwargs=ENV, progress=False)
    seen = []
    replayed = replay_episode(spin, "nav-2", 7, lambda env: seen.append(env.world_poses()), env_kwargs=ENV)
    assert replayed == result.records[2]
    assert len(seen) == replayed.length + 1  # after the reset and after every step


def test_failure_videos_are_written_and_reproduced(tmp_path):
    result = evaluate(spin, "nav-1", n_episodes=2, seed=0, env_kwargs=ENV, progress=False)
    assert all(r.failure == "lost" for r in result.records)
    entries = write_failure_videos(spin, result, tmp_path, per_kind=1, env_kwargs=ENV)
    assert len(entries) == 1 and entries[0]["reproduced"]
    frames = imageio.mimread(tmp_path / entries[0]["video"])
    assert len(frames) == result.records[0].length + 1 and frames[0].shape == (392, 720, 3)
    assert (tmp_path / entries[0]["top_down"]).stat().st_size > 0
    index = VideoIndex.read(tmp_path / "index.json").settings
    assert list(index) == ["nav-1"] and index["nav-1"][0]["record"]["seed"] == 0
    assert not list(tmp_path.glob(".*"))  # no temporary file left behind


def test_pick_failures_keeps_order_and_kinds():
    def rec(seed, failure):
        return EpisodeRecord(1.0, 10, failure is None, failure, 0.0, 0, 2, seed)

    records = [
        rec(0, "lost"),
        rec(1, None),
        rec(2, "mislead"),
        rec(3, "lost"),
        rec(4, "lost"),
        rec(5, "mislead"),
    ]
    assert [r.seed for r in pick_failures(records, 2)] == [2, 5, 0, 3]
    assert pick_failures(records, 0) == []
    with pytest.raises(ValueError, match="per_kind"):
        pick_failures(records, -1)


def test_map_marks_seen_players():
    from sb3_avt.envs.scenes import SCENES

    scene = SCENES["simple_room"]
    poses = np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0]])
    plain = map_frame(scene, poses, np.array([False, False]), size=120)
    ringed = map_frame(scene, poses, np.array([False, True]), size=120)
    assert plain.shape == (120, 120, 3) and (plain != ringed).any()


def test_entry_point_flags_an_unseeded_tracker(tmp_path, capsys):
    out = tmp_path / "videos"
    args = ["--tracker", "random", "--settings", "nav-0", "--episodes", "2", "--max-steps", "60"]
    main([*args, "--renderer", "tiny", "--videos", str(out), "--videos-per-kind", "1", "--no-progress"])
    index = VideoIndex.read(out / "index.json").settings
    assert index["nav-0"] and not index["nav-0"][0]["reproduced"]  # its generator is not reseeded
    assert "failure videos" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main([*args, "--videos", str(out), "--videos-per-kind", "-1"])


def test_a_passive_trackers_box_is_drawn():
    from sb3_avt.evaluation.videos import compose

    view = np.zeros((64, 64, 3), np.uint8)
    map_img = np.full((120, 120, 3), 250, np.uint8)
    plain = compose(view, map_img, "t")
    boxed = compose(view, map_img, "t", box=(10, 10, 20, 30))
    assert plain.shape == boxed.shape == (152, 240, 3)
    assert (boxed[:120, :120] != plain[:120, :120]).any() and (boxed[:, 120:] == plain[:, 120:]).all()
