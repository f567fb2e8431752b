"""The README's main job writes its video, plot and metrics."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v2 as imageio
import pytest

from sb3_avt.demo import main
from sb3_avt.pool.zoo import Zoo

SHIPPED = Path(__file__).resolve().parents[1] / "zoo" / "meta"


def test_demo_writes_outputs(tmp_path):
    metrics = main(["--out", str(tmp_path), "--steps", "30", "--image-size", "48", "--tracker", "follower"])
    assert metrics["tracker"] == "privileged follower"
    assert metrics["EL"] <= 30
    assert json.loads((tmp_path / "metrics.json").read_text()) == metrics
    frames = imageio.mimread(tmp_path / "first_person.mp4")
    assert len(frames) == metrics["EL"] + 1
    assert imageio.imread(tmp_path / "top_down.png").ndim == 3
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "temp files left behind"


def test_auto_falls_back_to_the_follower_without_a_student_and_student_refuses(tmp_path, capsys):
    empty = Zoo.create(tmp_path / "pool")
    metrics = main(["--out", str(tmp_path / "a"), "--steps", "5", "--zoo", str(empty.root)])
    assert metrics["tracker"] == "privileged follower"
    with pytest.raises(SystemExit) as exit_:
        main(["--out", str(tmp_path / "b"), "--steps", "5", "--zoo", str(empty.root), "--tracker", "student"])
    assert exit_.value.code == 2 and "no full-method student" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()


def test_the_shipped_student_plays_the_demo_from_its_camera(tmp_path):
    pool = Zoo.open(SHIPPED)
    if not any(e.metrics.get("student") for e in pool.entries("tracker")):
        pytest.skip("no student shipped in zoo/meta")
    metrics = main(["--out", str(tmp_path), "--steps", "20"])
    assert metrics["tracker"].startswith("student (") and metrics["EL"] <= 20
    assert len(imageio.mimread(tmp_path / "first_person.mp4")) == metrics["EL"] + 1
