"""The README's main job writes its video, plot and metrics."""

from __future__ import annotations

import json

import imageio.v2 as imageio

from sb3_avt.demo import main


def test_demo_writes_outputs(tmp_path):
    metrics = main(["--out", str(tmp_path), "--steps", "30", "--image-size", "48"])
    assert metrics["EL"] <= 30
    assert json.loads((tmp_path / "metrics.json").read_text()) == metrics
    frames = imageio.mimread(tmp_path / "first_person.mp4")
    assert len(frames) == metrics["EL"] + 1
    assert imageio.imread(tmp_path / "top_down.png").ndim == 3
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "temp files left behind"
