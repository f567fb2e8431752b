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


@pytest.mark.parametrize("pool", ["typo", "empty"])
def test_a_missing_pool_or_student_is_an_error_never_the_follower(tmp_path, capsys, pool):
    """``--zoo zoo/typo`` (or a pool without a student) exits 2 naming it; nothing is written."""
    zoo = tmp_path / "zoo" / "typo" if pool == "typo" else Zoo.create(tmp_path / "pool").root
    with pytest.raises(SystemExit) as exit_:
        main(["--out", str(tmp_path / "out"), "--steps", "5", "--zoo", str(zoo)])
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert exit_.value.code == 2 and str(zoo) in err
    assert ("valid: a pool folder" if pool == "typo" else "no full-method student") in err
    assert not (tmp_path / "out").exists()


def test_the_shipped_student_plays_the_demo_from_its_camera(tmp_path):
    pool = Zoo.open(SHIPPED)
    if not any(e.metrics.get("student") for e in pool.entries("tracker")):
        pytest.skip("no student shipped in zoo/meta")
    metrics = main(["--out", str(tmp_path), "--steps", "20"])
    assert metrics["tracker"].startswith("student (") and metrics["EL"] <= 20
    assert len(imageio.mimread(tmp_path / "first_person.mp4")) == metrics["EL"] + 1


def test_the_demo_plays_an_unseen_scene_and_refuses_looks_it_has_not(tmp_path, capsys):
    metrics = main(
        ["--out", str(tmp_path / "p"), "--steps", "20", "--scene", "parking", "--tracker", "follower"]
    )
    assert metrics["scene"] == "parking" and metrics["EL"] <= 20
    with pytest.raises(SystemExit) as exit_:
        main(["--out", str(tmp_path / "u"), "--scene", "urban", "--augment", "--tracker", "follower"])
    assert exit_.value.code == 2
    assert "--augment in scene 'urban'" in capsys.readouterr().err.strip().splitlines()[-1]
    assert not (tmp_path / "u").exists()
