"""Augmentation in the student's loss only: shapes, determinism under a seed, labels kept."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_avt.distill.augment import (
    ImageAugment,
    color_jitter,
    paste_textures,
    random_convolution,
    random_texture,
)
from sb3_avt.distill.buffer import WindowBatch
from sb3_avt.distill.config import DistillConfig
from sb3_avt.envs.labels import DISTRACTOR, STATIC, TARGET


def window_batch(seed: int = 0, b_size: int = 3, T: int = 4, side: int = 16) -> WindowBatch:
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 4, (b_size, T, side, side), dtype=np.uint8)
    return WindowBatch(
        images=rng.integers(0, 256, (b_size, T, side, side, 3), dtype=np.uint8),
        teacher_probs=np.full((b_size, T, 7), 1 / 7, np.float32),
        actions=np.zeros((b_size, T), np.int64),
        student_actions=np.zeros((b_size, T), np.int64),
        mask=np.ones((b_size, T), bool),
        episode_starts=np.zeros((b_size, T), np.float32),
        states=(np.zeros((b_size, 5), np.float32), np.zeros((b_size, 5), np.float32)),
        episode_index=np.arange(b_size),
        window_index=np.zeros(b_size, int),
        labels=labels,
    )


ALL = ImageAugment(color_jitter=0.4, random_conv_prob=0.5, paste_prob=0.5)


def test_transforms_keep_shape_and_dtype_and_repeat_under_a_seed():
    batch = window_batch()
    for transform in (
        lambda rng: color_jitter(batch.images, 0.4, rng),
        lambda rng: random_convolution(batch.images, np.array([True, False, True]), rng),
        lambda rng: paste_textures(batch.images, batch.labels, np.array([True, True, False]), rng),
        lambda rng: ALL(batch, rng).images,
    ):
        a, b = transform(np.random.default_rng(7)), transform(np.random.default_rng(7))
        assert a.shape == batch.images.shape and a.dtype == np.uint8
        np.testing.assert_array_equal(a, b)
        assert not np.array_equal(a, transform(np.random.default_rng(8)))
    assert random_texture(16, np.random.default_rng(0)).shape == (16, 16, 3)


def test_unchosen_windows_are_untouched():
    batch = window_batch()
    out = random_convolution(batch.images, np.array([False, True, False]), np.random.default_rng(0))
    np.testing.assert_array_equal(out[[0, 2]], batch.images[[0, 2]])
    assert not np.array_equal(out[1], batch.images[1])


def test_pasting_changes_background_and_static_pixels_only():
    batch = window_batch()
    out = paste_textures(batch.images, batch.labels, np.ones(3, bool), np.random.default_rng(1))
    players = np.isin(batch.labels, (TARGET, DISTRACTOR))
    np.testing.assert_array_equal(out[players], batch.images[players])
    assert (out[~players] != batch.images[~players]).any(axis=-1).mean() > 0.9
    static = batch.labels == STATIC
    assert (out[static] == out[static][0]).all(axis=-1).mean() < 0.5  # a texture, not a flat colour


def test_the_teachers_labels_and_the_label_maps_are_unchanged():
    batch = window_batch()
    out = ALL(batch, np.random.default_rng(3))
    assert out.teacher_probs is batch.teacher_probs and out.labels is batch.labels and out.mask is batch.mask
    assert not np.array_equal(out.images, batch.images)


def test_bad_settings_fail_with_one_clear_line():
    with pytest.raises(ValueError, match=r"paste_prob=1.5 invalid; valid: 0..1"):
        ImageAugment(paste_prob=1.5)
    with pytest.raises(ValueError, match="needs label maps"):
        ImageAugment(paste_prob=0.5)(
            window_batch().__class__(**{**vars(window_batch()), "labels": None}), None
        )
    with pytest.raises(ValueError, match=r"learner.color_jitter=-0.1 invalid; valid: 0..1"):
        DistillConfig.from_preset("quick", ["learner.color_jitter=-0.1"])
    with pytest.raises(
        ValueError, match=r"learner.paste_prob > 0 needs the label maps: set learner.labels=true"
    ):
        DistillConfig.from_preset("quick", ["learner.paste_prob=0.5"])
