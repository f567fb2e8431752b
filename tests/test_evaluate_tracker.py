"""Picking a pool's tracker, evaluating it in the paper's columns, and the report reading the files."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.models import make_student
from sb3_avt.envs.observations import TrackerView
from sb3_avt.evaluate_tracker import main
from sb3_avt.evaluation.columns import results_path, table_columns
from sb3_avt.evaluation.trackers import entry_method, student_entry, tracker_entry
from sb3_avt.pool.zoo import Zoo, ZooError
from sb3_avt.reporting.results_readme import collect_results
from sb3_avt.stages.tracker_columns import pick_columns

th.set_num_threads(1)


@pytest.fixture(scope="module")
def pool(tmp_path_factory, meta_model):
    """Two target-distractor snapshots, a meta tracker, and three students (full, no-attention, full again)."""
    zoo = Zoo.create(tmp_path_factory.mktemp("pool") / "meta")
    for step in (0, 100):
        zoo.add("target", meta_model("target", step), step, optimizer=False)
        zoo.add("distractor", meta_model("distractor", step + 1), step, optimizer=False)
    zoo.add("tracker", meta_model("tracker", 6), 150, metrics={"meta_tracker": True}, optimizer=False)
    config = DistillConfig.from_preset("quick", ["student.attention=false", "game.image_size=115"])
    for step, ablations in ((160, []), (170, ["no_attention"]), (180, [])):
        student = make_student(config, device="cpu")
        zoo.add("tracker", student, step, metrics={"student": True, "ablations": ablations}, optimizer=False)
    return zoo


def test_tracker_kinds_pick_their_entries(pool):
    assert tracker_entry(pool, "meta").step == 150
    assert student_entry(pool).step == 180  # the latest full-method student
    assert student_entry(pool, ["no_attention"]).step == 170
    assert tracker_entry(pool, "latest").step == 180
    assert [entry_method(tracker_entry(pool, k)) for k in ("meta", "student")] == ["teacher", "ours"]
    assert entry_method(student_entry(pool, ["no_attention"])) == "no_attention"
    with pytest.raises(ZooError, match="no no_curriculum student"):
        student_entry(pool, ["no_curriculum"])
    with pytest.raises(ValueError, match="unknown ablation 'no_teacher'"):
        student_entry(pool, ["no_teacher"])
    with pytest.raises(ValueError, match="select a student"):
        tracker_entry(pool, "meta", ["no_attention"])
    with pytest.raises(ValueError, match="unknown tracker kind"):
        tracker_entry(pool, "best")
    student = pool.load_policy(student_entry(pool))
    assert TrackerView.of(student.observation_space) == TrackerView("both", 115)
    assert TrackerView.of(pool.load_policy(tracker_entry(pool, "meta")).observation_space) == TrackerView()
    # a visual RL baseline's model stores SB3's transposed image space, channels first
    assert TrackerView.of(spaces.Box(0, 255, (3, 120, 120), np.uint8)) == TrackerView("image", 120)
    assert TrackerView.of(spaces.Box(0, 255, (96, 96, 3), np.uint8)) == TrackerView("image", 96)
    with pytest.raises(ValueError, match="cannot track here"):
        TrackerView.of(spaces.Discrete(7))
    with pytest.raises(ValueError, match="unknown observation 'depth'"):
        TrackerView("depth")


def test_visual_rl_methods_keep_their_key(pool, meta_model, tmp_path):
    baselines = Zoo.create(tmp_path / "sarl_plus")
    entry = baselines.add(
        "tracker", meta_model("tracker", 1), 7, metrics={"method": "sarl+"}, optimizer=False
    )
    assert entry_method(entry) == "sarl+"
    other = baselines.add(
        "tracker", meta_model("tracker", 2), 8, metrics={"method": "no_teacher"}, optimizer=False
    )
    assert entry_method(other) == "no_teacher_student"
    assert results_path(tmp_path, "sarl+", "urban").name == "sarl_plus_urban.json"
    assert results_path(tmp_path, "Ours, pilot (50K)", "parking").name == "ours_pilot_50k_parking.json"


def test_columns_can_be_picked_by_name():
    columns = table_columns(["simple_room", "transfer"])
    assert pick_columns(columns, ["urban:nav-4", "simple_room:nav-3"]) == [
        ("simple_room", "nav-3"),
        ("urban", "nav-4"),
    ]


def test_columns_follow_the_paper_tables():
    assert table_columns(["ablation"]) == [("simple_room", "nav-4"), ("simple_room", "meta-2")]
    columns = table_columns(["simple_room", "ablation", "transfer"])
    assert len(columns) == 8 and columns.count(("simple_room", "nav-4")) == 1
    assert columns[-2:] == [("urban", "nav-4"), ("parking", "nav-2")]
    with pytest.raises(ValueError, match="unknown table 'nav'"):
        table_columns(["nav"])


def test_the_student_in_the_ablation_columns_then_the_report(pool, tmp_path, capsys):
    """The student reads its camera in Nav-4 and Meta-2 (pool teams); a rerun adds to the file."""
    out = tmp_path / "results" / "student"
    args = [
        "--zoo",
        str(pool.root),
        "--episodes",
        "2",
        "--max-steps",
        "8",
        "--out",
        str(out),
        "--no-progress",
    ]
    rows = main([*args, "--tables", "ablation"])
    assert set(rows["simple_room"]) == {"Nav-4", "Meta-2"}
    data = json.loads((out / "ours_simple_room.json").read_text())
    assert data["method"] == "ours" and data["observation"] == "both" and data["image_size"] == 115
    assert data["tracker"].endswith(student_entry(pool).file) and data["tracker_metrics"]["student"] is True
    assert all(r["episodes"] == 2 and r["EL"] <= 8 for r in data["rows"].values())
    assert data["timing"].keys() == {"Nav-4", "Meta-2"} and data["timing"]["Nav-4"]["cpu_seconds"] > 0
    main([*args, "--tables", "transfer"])
    assert json.loads((out / "ours_urban.json").read_text())["rows"].keys() == {"Nav-4"}
    found = collect_results(tmp_path / "results")
    got = {(m.method, m.scene, m.setting) for m in found.measured}
    assert {("ours", "simple_room", "nav-4"), ("ours", "simple_room", "meta-2")} <= got
    assert {("ours", "urban", "nav-4"), ("ours", "parking", "nav-2")} <= got
    # the same tracker and rules again: the settings it holds are skipped (a rerun resumes) ...
    before = (out / "ours_simple_room.json").read_text()
    assert main([*args, "--tables", "simple_room", "ablation"]).keys() == {"simple_room"}
    resumed = json.loads((out / "ours_simple_room.json").read_text())
    assert resumed["rows"]["Nav-4"] == json.loads(before)["rows"]["Nav-4"]  # kept, not re-run
    assert resumed["rows"].keys() == {"Nav-0", "Nav-1", "Nav-2", "Nav-3", "Nav-4", "Meta-2"}
    assert main([*args, "--tables", "ablation"]) == {}  # nothing left to do
    # ... unless --redo; the file lists every command that made it
    main([*args, "--tables", "ablation", "--method", "ours", "--redo"])
    again = json.loads((out / "ours_simple_room.json").read_text())
    assert len(again["commands"]) == 3 and len(again["rows"]) == 6
    assert len(again["timing"]) == 6
    # a pilot filed under a name of its own never stands in for the method's row
    main([*args, "--tables", "ablation", "--tracker", "meta", "--method", "teacher, 8-step pilot"])
    pilot = json.loads(results_path(out, "teacher, 8-step pilot", "simple_room").read_text())
    assert "--method 'teacher, 8-step pilot'" in pilot["command"]  # a command a shell takes back
    assert "teacher, 8-step pilot" in {m.method for m in collect_results(tmp_path / "results").measured}


def test_bad_input_is_refused_before_evaluating(pool, tmp_path, meta_model, capsys):
    args = ["--zoo", str(pool.root), "--out", str(tmp_path / "out"), "--no-progress"]
    with pytest.raises(SystemExit):
        main([*args, "--ablation", "no_curriculum"])
    assert "no no_curriculum student" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([*args, "--episodes", "0"])
    assert "argument --episodes: '0' invalid; valid: a positive int" in capsys.readouterr().err
    lone = Zoo.create(tmp_path / "lone")
    lone.add("tracker", meta_model("tracker", 3), 5, metrics={"method": "sarl"}, optimizer=False)
    with pytest.raises(SystemExit):  # Meta-2 needs a pool with teams: refused before any episode
        main(
            [
                "--zoo",
                str(lone.root),
                "--tracker",
                "latest",
                "--tables",
                "ablation",
                "--out",
                str(tmp_path / "o"),
            ]
        )
    assert "no 'target' snapshot" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    with pytest.raises(SystemExit):
        main([*args, "--zoo", str(tmp_path / "missing")])
    with pytest.raises(SystemExit):
        main([*args, "--tables", "transfer", "--columns", "simple_room:nav-3"])
    assert "--columns 'simple_room:nav-3' is not a column" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # --step names an entry, which must be a student for --tracker student
        main([*args, "--step", "150"])
    assert "--step 150: the tracker there is not a student" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([*args, "--step", "151"])
    assert "no 'tracker' checkpoint at step 151" in capsys.readouterr().err


def test_step_picks_one_of_several_students(pool, tmp_path):
    out = tmp_path / "older"
    args = ["--zoo", str(pool.root), "--episodes", "1", "--max-steps", "4", "--no-progress"]
    main([*args, "--step", "160", "--columns", "simple_room:nav-0", "--out", str(out)])
    data = json.loads((out / "ours_simple_room.json").read_text())
    assert data["tracker"].endswith(pool.get("tracker", 160).file) and "--step 160" in data["command"]


def test_the_collision_rule_is_recorded_and_a_rerun_under_another_keeps_nothing(pool, tmp_path):
    out = tmp_path / "rules"
    args = [
        "--zoo",
        str(pool.root),
        "--episodes",
        "1",
        "--max-steps",
        "4",
        "--no-progress",
        "--out",
        str(out),
    ]
    args += ["--columns", "simple_room:nav-0"]
    main([*args, "--collision", "players"])
    path = out / "ours_simple_room.json"
    data = json.loads(path.read_text())
    assert data["collision"] == "players" and "--collision players" in data["command"]
    main(args)  # the trained rule: the players-rule rows are not kept as if they were its own
    again = json.loads(path.read_text())
    assert again["collision"] == "contact" and len(again["commands"]) == 1


def test_evaluate_plays_a_pools_student_one_episode_at_a_time(pool, tmp_path, capsys):
    """``evaluate --zoo --pool-tracker student``: the sequential runner (and its videos) for a student."""
    from sb3_avt.evaluate import main as evaluate_main
    from sb3_avt.measure.results import load_results

    out = tmp_path / "student_nav.json"
    args = ["--zoo", str(pool.root), "--settings", "nav-1", "--episodes", "1", "--max-steps", "6"]
    evaluate_main([*args, "--pool-tracker", "student", "--out", str(out), "--no-progress"])
    results, meta = load_results(out)
    assert meta["method"] == "ours" and meta["tracker"].endswith(student_entry(pool).file)
    assert meta["env_kwargs"]["observation"] == "both" and meta["env_kwargs"]["image_size"] == 115
    assert results["nav-1"].records[0].length <= 6
    with pytest.raises(SystemExit):
        evaluate_main([*args, "--pool-tracker", "student", "--ablation", "no_curriculum"])
    assert "no no_curriculum student" in capsys.readouterr().err
    named = (
        tmp_path / "named.json"
    )  # --method: an ablation that is not one of the paper's files under its name
    evaluate_main(
        [*args, "--pool-tracker", "student", "--out", str(named), "--no-progress", "--method", "w/o x"]
    )
    assert load_results(named)[1]["method"] == "w/o x"


def test_columns_as_ray_tasks_give_the_local_rows(pool, tmp_path):
    """``--backend ray``: every column a Ray task loading the tracker from its pool; the same
    seeds give the same rows as the local run, and this process writes the file."""
    pytest.importorskip("ray")
    args = [
        "--zoo",
        str(pool.root),
        "--episodes",
        "2",
        "--max-steps",
        "6",
        "--no-progress",
        "--tables",
        "ablation",
    ]
    local = main([*args, "--out", str(tmp_path / "local")])
    remote = main([*args, "--out", str(tmp_path / "ray"), "--backend", "ray"])
    assert remote == local and set(local["simple_room"]) == {"Nav-4", "Meta-2"}
    data = json.loads((tmp_path / "ray" / "ours_simple_room.json").read_text())
    assert data["rows"] == json.loads((tmp_path / "local" / "ours_simple_room.json").read_text())["rows"]
    assert data["timing"].keys() == {"Nav-4", "Meta-2"} and "--backend ray" in data["command"]
    import ray

    assert not ray.is_initialized()  # the local instance it started is shut down
