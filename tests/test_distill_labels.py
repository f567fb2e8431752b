"""Free labels (issue 38): every training frame's per-pixel class map, from the same render, stored
beside the frame and returned in the window batches; training data only, never a tracker's input."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch as th

from sb3_avt.distill.buffer import EpisodeBuffer, compress_frame
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.learner import flip_windows
from sb3_avt.distill.models import make_student_policy, teacher_entry
from sb3_avt.distill.sampler import make_sampler
from sb3_avt.envs.config import EnvConfig
from sb3_avt.envs.labels import BACKGROUND, DISTRACTOR, STATIC, TARGET, label_lookup, label_map
from sb3_avt.envs.tracking_env import TrackingParallelEnv

th.set_num_threads(1)

LABELLED = ["game.max_steps=10", "learner.window=4", "game.renderer=tiny", "learner.labels=true"]


def test_label_lookup_maps_bodies_to_classes_and_rejects_a_bad_count():
    lut = label_lookup(floor=0, players=[5, 6, 7, 8], active=3, num_bodies=9)
    seg = np.array([[-1, 0, 3], [5, 6, 7], [8, 4, 1]])
    expected = [
        [BACKGROUND, BACKGROUND, STATIC],
        [BACKGROUND, TARGET, DISTRACTOR],
        [BACKGROUND, STATIC, STATIC],
    ]
    np.testing.assert_array_equal(label_map(seg, lut), expected)
    with pytest.raises(ValueError, match="active=1 invalid"):
        label_lookup(0, [5, 6], active=1, num_bodies=7)


def test_env_labels_come_from_the_rendered_views_segmentation_and_change_no_observation():
    config = EnvConfig(
        observation="both", num_distractors=2, image_size=64, random_obstacles=2, renderer="tiny"
    )
    plain, labelled = TrackingParallelEnv(config), TrackingParallelEnv(config)
    labelled.record_labels = True
    try:
        obs_a, _ = plain.reset(seed=4)
        obs_b, _ = labelled.reset(seed=4)
        for _ in range(6):
            np.testing.assert_array_equal(obs_a["tracker"]["image"], obs_b["tracker"]["image"])
            assert set(obs_b["tracker"]) == set(obs_a["tracker"]) and "labels" not in obs_b["tracker"]
            labels = labelled.tracker_labels()
            _, seg = labelled.world.render(labelled.poses[0], segmentation=True)
            w = labelled.world
            lut = label_lookup(w.floor, w.players, len(labelled.world_poses()), len(lut_bodies(w)))
            np.testing.assert_array_equal(labels, label_map(seg, lut))
            np.testing.assert_array_equal(labels, plain.tracker_labels())  # without the flag: one more render
            assert labels.dtype == np.uint8 and labels.shape == (64, 64) and labels.max() <= DISTRACTOR
            actions = {a: 1 for a in plain.agents}
            obs_a, *_ = plain.step(actions)
            obs_b, *_ = labelled.step(actions)
    finally:
        plain.close()
        labelled.close()


def lut_bodies(world) -> range:
    return range(max(world.floor, *world.players, *world.walls, *world.obstacles, 64) + 1)


def test_sampler_stores_label_maps_beside_the_frames(tiny_pool):
    def collect(labels: bool):
        overrides = LABELLED if labels else LABELLED[:-1]
        config = DistillConfig.from_preset("quick", overrides)
        th.manual_seed(0)
        sampler = make_sampler(
            config, tiny_pool, teacher_entry(tiny_pool), make_student_policy(config), seed=3
        )
        try:
            return sampler.collect(min_episodes=1)[0]
        finally:
            sampler.close()

    with_labels, without = collect(True), collect(False)
    assert without.labels is None
    # Same reset seed, same first view (later steps are not bit-reproducible across two samplers
    # even without labels: a pre-existing float jitter of about 1e-5 in the teacher's probabilities).
    assert with_labels.frames[0] == without.frames[0]
    maps = with_labels.label_maps()
    assert maps.shape == (with_labels.length, 120, 120) and maps.dtype == np.uint8
    assert set(np.unique(maps)) <= {BACKGROUND, STATIC, TARGET, DISTRACTOR}
    assert with_labels.nbytes() > without.nbytes()
    buffer = EpisodeBuffer(4, 4)
    buffer.add(with_labels)
    batch = buffer.windows(np.array([0, 0]), np.array([0, with_labels.num_windows - 1]))
    assert batch.labels is not None and batch.labels.shape == (2, 4, 120, 120)
    np.testing.assert_array_equal(batch.labels[0], maps[:4])
    assert not batch.labels[~batch.mask].any()  # padding is background


def small_episode(rng: np.random.Generator, labelled: bool, length: int = 6):
    from sb3_avt.distill.buffer import Episode

    frames = rng.integers(0, 256, (length, 8, 8, 3), dtype=np.uint8)
    maps = rng.integers(0, 4, (length, 8, 8), dtype=np.uint8)
    probs = np.full((length, 7), 1 / 7, np.float32)
    return Episode(
        frames=[compress_frame(f) for f in frames],
        frame_shape=(8, 8, 3),
        teacher_probs=probs,
        actions=np.zeros(length, np.int8),
        student_actions=np.zeros(length, np.int8),
        episode_starts=np.arange(length) == 0,
        states=np.zeros((-(-length // 4), 2, 3), np.float16),
        window=4,
        labels=[compress_frame(m) for m in maps] if labelled else None,
    ), maps


def test_batches_carry_labels_only_when_every_episode_has_them_and_flips_mirror_them():
    rng = np.random.default_rng(0)
    buffer = EpisodeBuffer(4, 4)
    (labelled, maps), (plain, _) = small_episode(rng, True), small_episode(rng, False)
    buffer.add(labelled)
    buffer.add(plain)
    assert buffer.windows(np.array([0, 1]), np.array([0, 0])).labels is None
    batch = buffer.windows(np.array([0, 0]), np.array([0, 1]))
    np.testing.assert_array_equal(batch.labels[1, :2], maps[4:])
    flipped = flip_windows(batch, np.array([True, False]))
    np.testing.assert_array_equal(flipped.labels[0], batch.labels[0][:, :, ::-1])
    np.testing.assert_array_equal(flipped.labels[1], batch.labels[1])
    np.testing.assert_array_equal(flipped.images[0], batch.images[0][:, :, ::-1])
    with pytest.raises(ValueError, match="no label maps"):
        plain.label_maps()
    with pytest.raises(ValueError, match="6 frames but 2 label maps"):
        replace(labelled, labels=labelled.labels[:2])


#: The only modules that may touch the label maps: the env that makes them, the sampler that stores
#: them, the buffer that keeps them and the learner's training-only consumers.
LABEL_READERS = {
    "envs/tracking_env.py",
    "envs/labels.py",
    "distill/sampler.py",
    "distill/buffer.py",
    "distill/learner.py",
    "distill/perception.py",
    "evaluation/seeing.py",  # draws the true labels beside the tracker's maps; hands the tracker its image only
    "reporting/seeing_figure.py",  # draws them; plays no game
    "distill/augment.py",
    "distill/config.py",
}


def test_no_evaluation_baseline_or_predict_path_hands_the_labels_to_a_tracker():
    package = Path(__file__).resolve().parents[1] / "sb3_avt"
    words = ("tracker_labels", "record_labels", "label_maps", "batch.labels", "envs.labels", "learner.labels")
    readers = {
        p.relative_to(package).as_posix()
        for p in package.rglob("*.py")
        if any(w in p.read_text(encoding="utf-8") for w in words)
    }
    assert readers <= LABEL_READERS, f"label maps read outside training: {sorted(readers - LABEL_READERS)}"
    config = DistillConfig.from_preset("quick", LABELLED)
    student = make_student_policy(config)
    assert "labels" not in str(student.observation_space)
    action, _ = student.predict({"image": np.zeros((1, 120, 120, 3), np.uint8)}, episode_start=np.ones(1))
    assert action.shape == (1,)
