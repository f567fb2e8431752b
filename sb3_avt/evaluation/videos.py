"""Videos of evaluation episodes, typically failures: the tracker's camera beside a top-down map.

An evaluation keeps each episode's seed, and :func:`~sb3_avt.measure.runner.replay_episode`
runs that episode again with the same random draws, so frames are only rendered for the few
episodes worth watching. :func:`write_failure_videos` picks the first failures of each kind
("lost", "mislead") of an :class:`~sb3_avt.measure.runner.EvaluationResult`, replays them and
writes, per episode, an MP4 (left: the tracker's first-person view; right: the room from above with
the view cone, the target in red, distractors in orange, a ring on every player the tracker sees;
below: step, whether the target is seen, the lost counter and the distractors in view; a two-stage
tracker's box, from the frame before, in yellow) and the matplotlib top-down plot of the whole episode.

    python -m sb3_avt.evaluate --zoo zoo/meta --settings nav-4 --episodes 100 --videos results/videos

The replayed record is checked against the evaluated one; a mismatch (a tracker whose randomness
the runner does not seed) is reported in the index rather than silently filed under a wrong label.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

import cv2
import imageio.v2 as imageio
import numpy as np

from sb3_avt.common.cli import int_in
from sb3_avt.common.config_io import write_file_atomic
from sb3_avt.envs.constants import FOV_DEG, PLAYER_RADIUS, VIEW_RANGE
from sb3_avt.envs.scenes import SceneSpec
from sb3_avt.envs.topdown import plot_episode
from sb3_avt.measure.metrics import FAILURE_KINDS, EpisodeRecord
from sb3_avt.measure.results import VideoIndex
from sb3_avt.measure.runner import EvaluationResult, replay_episode

#: RGB colours of the players on the map.
COLOURS = {"tracker": (31, 119, 180), "target": (214, 39, 40), "distractor": (255, 127, 14)}
_PANEL = 360
_STRIP = 32


def add_video_arguments(parser: argparse.ArgumentParser) -> None:
    """``--videos DIR`` and ``--videos-per-kind N`` for an evaluation entry point."""
    parser.add_argument(
        "--videos",
        type=Path,
        help="replay failed episodes and write their videos and top-down plots in this folder",
    )
    parser.add_argument(
        "--videos-per-kind",
        type=int_in(0),
        default=2,
        help="lost and mislead episodes per setting (default: 2)",
    )


def pick_failures(records: list[EpisodeRecord], per_kind: int) -> list[EpisodeRecord]:
    """The first ``per_kind`` failed episodes of each kind, in evaluation order (seeded ones only)."""
    if per_kind < 0:
        raise ValueError(f"per_kind={per_kind!r} invalid; valid: >= 0")
    picked: list[EpisodeRecord] = []
    for kind in FAILURE_KINDS:
        picked += [r for r in records if r.failure == kind and r.seed is not None][:per_kind]
    return picked


def map_frame(scene: SceneSpec, poses: np.ndarray, visible: np.ndarray, size: int = _PANEL) -> np.ndarray:
    """The room from above as an RGB ``(size, size, 3)`` image: walls, obstacles, players, view cone.

    Args:
        scene: the layout.
        poses: ``(N, 3)`` world poses, tracker first, then the target and the distractors.
        visible: ``(N,)`` whether the tracker sees each player now.
    """
    scale = (size - 8) / (2 * max(scene.half_x, scene.half_y))

    def px(x: float, y: float) -> tuple[int, int]:
        return int(round(size / 2 + x * scale)), int(round(size / 2 - y * scale))

    img = np.full((size, size, 3), 250, np.uint8)
    cv2.rectangle(img, px(-scene.half_x, scene.half_y), px(scene.half_x, -scene.half_y), (40, 40, 40), 2)
    for b in scene.obstacles:
        cv2.rectangle(img, px(b.x - b.hx, b.y + b.hy), px(b.x + b.hx, b.y - b.hy), (140, 140, 140), -1)
    x, y, yaw = poses[0]
    cone = [px(x, y)] + [
        px(x + VIEW_RANGE * math.cos(a), y + VIEW_RANGE * math.sin(a))
        for a in np.linspace(yaw - math.radians(FOV_DEG / 2), yaw + math.radians(FOV_DEG / 2), 16)
    ]
    overlay = img.copy()
    cv2.fillPoly(overlay, [np.array(cone, np.int32)], (200, 220, 245))
    img = cv2.addWeighted(overlay, 0.6, img, 0.4, 0)
    radius = max(2, int(round(PLAYER_RADIUS * scale)))
    for k in range(len(poses) - 1, -1, -1):  # the tracker and the target drawn last, on top
        role = "tracker" if k == 0 else "target" if k == 1 else "distractor"
        cx, cy = px(poses[k, 0], poses[k, 1])
        cv2.circle(img, (cx, cy), radius, COLOURS[role], -1, cv2.LINE_AA)
        if visible[k]:
            cv2.circle(img, (cx, cy), radius + 3, (20, 160, 20), 2, cv2.LINE_AA)
        heading = px(poses[k, 0] + 0.45 * math.cos(poses[k, 2]), poses[k, 1] + 0.45 * math.sin(poses[k, 2]))
        cv2.line(img, (cx, cy), heading, (0, 0, 0), 1, cv2.LINE_AA)
    return img


def compose(
    view: np.ndarray, map_img: np.ndarray, text: str, box: tuple[float, float, float, float] | None = None
) -> np.ndarray:
    """First-person view (upscaled to the map's height) beside the map, a text strip below.

    ``box`` ``(x, y, w, h)`` in the view's pixels (a passive tracker's box) is drawn in yellow.
    """
    h = map_img.shape[0]
    scale = h / view.shape[0]
    view = cv2.resize(view, (h, h), interpolation=cv2.INTER_NEAREST)
    if box is not None:
        x, y, w, bh = (int(round(v * scale)) for v in box)
        cv2.rectangle(view, (x, y), (x + w, y + bh), (255, 220, 0), 2)
    frame = np.full((h + _STRIP, 2 * h, 3), 255, np.uint8)
    frame[:h, :h], frame[:h, h:] = view, map_img
    cv2.putText(frame, text, (6, h + 21), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    return frame


class _Capture:
    """``on_step`` for :func:`replay_episode`: one composed frame and the poses per step."""

    def __init__(self, label: str, tracker: Any = None) -> None:
        self.label = label
        self.tracker = tracker
        self.frames: list[np.ndarray] = []
        self.poses: list[np.ndarray] = []
        self.scene: SceneSpec | None = None
        self.names: list[str] = []

    def __call__(self, env: Any) -> None:
        if self.scene is None:
            self.scene = env.scene
            self.names = ["tracker", "target"] + [f"distractor_{j}" for j in range(env.num_distractors)]
        status = env.tracker_status()
        poses = env.world_poses()
        text = (
            f"{self.label}  step {status['step']:3d}  target {'seen' if status['target_visible'] else 'NOT seen'}"
            f"  lost {status['lost_steps']:2d}/50  distractors in view {status['distractors_in_view']}"
        )
        box = getattr(self.tracker, "box", None)  # a two-stage tracker's box, from the frame before
        frame = compose(env.tracker_view(), map_frame(env.scene, poses, env.visible), text, box)
        self.frames.append(frame)
        self.poses.append(poses)


def write_episode_video(
    tracker: Any,
    result: EvaluationResult,
    record: EpisodeRecord,
    out: Path,
    opponents: Mapping[str, Any] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    deterministic: bool = False,
    fps: int = 10,
) -> dict[str, Any]:
    """Replay ``record`` of ``result`` and write ``<setting>_<kind>_seed<k>.mp4`` and ``.png`` in ``out``.

    Returns:
        An index entry: files, the evaluated record, and whether the replay reproduced it.
    """
    if record.seed is None:
        raise ValueError("the record has no seed: only seeded evaluation episodes can be replayed")
    kind = record.failure or "success"
    stem = f"{result.setting.lower()}_{kind}_seed{record.seed}"
    capture = _Capture(f"{result.setting} seed {record.seed}", tracker)
    replayed = replay_episode(
        tracker, result.setting, record.seed, capture, opponents, env_kwargs, deterministic
    )
    out.mkdir(parents=True, exist_ok=True)
    write_file_atomic(
        out / f"{stem}.mp4",
        lambda p: imageio.mimwrite(p, capture.frames, fps=fps, macro_block_size=8, quality=4),
    )
    fig = plot_episode(
        capture.scene,
        np.stack(capture.poses),
        capture.names,
        title=f"{result.setting}, seed {record.seed}: EL {replayed.length}, {kind}",
    )
    write_file_atomic(out / f"{stem}.png", lambda p: fig.savefig(p, dpi=100, format="png"))
    import matplotlib.pyplot as plt

    plt.close(fig)
    reproduced = (replayed.length, replayed.failure) == (record.length, record.failure) and math.isclose(
        replayed.episode_return, record.episode_return, rel_tol=1e-6, abs_tol=1e-6
    )
    return {
        "setting": result.setting,
        "video": f"{stem}.mp4",
        "top_down": f"{stem}.png",
        "record": asdict(record),
        "reproduced": reproduced,
        "replayed": asdict(replayed),
    }


def write_failure_videos(
    tracker: Any,
    result: EvaluationResult,
    out: str | os.PathLike,
    per_kind: int = 2,
    opponents: Mapping[str, Any] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    deterministic: bool = False,
) -> list[dict[str, Any]]:
    """Videos of the first ``per_kind`` lost and mislead episodes of ``result`` (see the module doc).

    ``tracker``, ``opponents``, ``env_kwargs`` and ``deterministic`` must be those of the evaluation.
    Appends the entries to ``out/index.json`` (one list per setting, rewritten atomically).
    """
    out = Path(out)
    entries = [
        write_episode_video(tracker, result, r, out, opponents, env_kwargs, deterministic)
        for r in pick_failures(result.records, per_kind)
    ]
    out.mkdir(parents=True, exist_ok=True)
    index_path = out / "index.json"
    index = VideoIndex.read(index_path) if index_path.is_file() else VideoIndex()
    index.settings[result.setting] = entries
    index.write(index_path)
    return entries
