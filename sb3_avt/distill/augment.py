"""Augmentation of the student's images inside its loss only (issue 38; SECANT's recipe).

The teacher labels the clean, grounded state; the student is graded on transformed pixels of the
same steps, so it has to become invariant to what changes: colours and light
(:func:`color_jitter`), the local filter response of textures (:func:`random_convolution`, Lee et
al. 2020) and the background's look (:func:`paste_textures`, through the label maps, leaving the
target and distractor pixels as they are). Each window gets one draw, shared by its steps, so the
recurrent student sees a coherent clip. Every draw comes from the caller's ``np.random.Generator``;
the teacher's probabilities and the label maps are never changed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import torch as th
from torch.nn import functional

from sb3_avt.distill.buffer import WindowBatch
from sb3_avt.envs.labels import BACKGROUND, STATIC


def _check(images: np.ndarray) -> None:
    if images.dtype != np.uint8 or images.ndim != 5 or images.shape[-1] != 3:
        raise ValueError(f"images must be (B, T, H, W, 3) uint8, got {images.shape} {images.dtype}")


def color_jitter(images: np.ndarray, strength: float, rng: np.random.Generator) -> np.ndarray:
    """Per window: channel gains and brightness in ``1 +- strength``, contrast about the mean in
    ``1 +- strength``. ``images`` ``(B, T, H, W, 3)`` uint8; returns a new array."""
    _check(images)
    b_size = images.shape[0]
    gains = rng.uniform(1 - strength, 1 + strength, (b_size, 1, 1, 1, 3))
    brightness = rng.uniform(1 - strength, 1 + strength, (b_size, 1, 1, 1, 1))
    contrast = rng.uniform(1 - strength, 1 + strength, (b_size, 1, 1, 1, 1))
    x = images.astype(np.float32) * (gains * brightness).astype(np.float32)
    mean = x.mean(axis=(1, 2, 3, 4), keepdims=True)
    x = (x - mean) * contrast.astype(np.float32) + mean
    return np.clip(x, 0, 255).astype(np.uint8)


def random_convolution(images: np.ndarray, chosen: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The ``chosen`` windows through a random 3x3 RGB->RGB convolution each (He-normal weights),
    rescaled to the window's own 0..255 range; the others unchanged."""
    _check(images)
    out = images.copy()
    for b in np.flatnonzero(chosen):
        weight = rng.normal(0.0, np.sqrt(2.0 / 27.0), (3, 3, 3, 3)).astype(np.float32)
        x = th.from_numpy(images[b]).permute(0, 3, 1, 2).float() / 255.0  # (T, 3, H, W)
        y = functional.conv2d(x, th.from_numpy(weight), padding=1)
        y = (y - y.min()) / (y.max() - y.min()).clamp_min(1e-6)
        out[b] = (y * 255.0).round().permute(0, 2, 3, 1).to(th.uint8).numpy()
    return out


def random_texture(side: int, rng: np.random.Generator) -> np.ndarray:
    """A ``(side, side, 3)`` uint8 texture: a random grid of 2..12 cells a side of random colours,
    blended with random stripes, plus pixel noise."""
    cells = int(rng.integers(2, 13))
    grid = rng.integers(0, 256, (cells, cells, 3)).astype(np.float32)
    index = np.arange(side) * cells // side
    texture = grid[index][:, index]
    period = rng.uniform(3.0, side / 2)
    angle = rng.uniform(0.0, np.pi)
    yy, xx = np.mgrid[:side, :side]
    stripes = 0.5 + 0.5 * np.sin(2 * np.pi * (xx * np.cos(angle) + yy * np.sin(angle)) / period)
    colour = rng.integers(0, 256, 3).astype(np.float32)
    mix = rng.uniform(0.0, 0.6)
    texture = (1 - mix) * texture + mix * stripes[..., None] * colour
    texture += rng.normal(0.0, rng.uniform(0.0, 12.0), texture.shape)
    return np.clip(texture, 0, 255).astype(np.uint8)


def paste_textures(
    images: np.ndarray, labels: np.ndarray, chosen: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """In the ``chosen`` windows, one random texture on the background pixels and another on the
    static ones (walls, obstacles), for all their steps; target and distractor pixels untouched.

    Args:
        images: ``(B, T, H, W, 3)`` uint8.
        labels: ``(B, T, H, W)`` uint8 label maps (:mod:`sb3_avt.envs.labels`).
        chosen: ``(B,)`` bool.
        rng: draws the textures.
    """
    _check(images)
    if labels.shape != images.shape[:4]:
        raise ValueError(f"labels {labels.shape} do not match images {images.shape[:4]}")
    out = images.copy()
    side = images.shape[2]
    for b in np.flatnonzero(chosen):
        for cls in (BACKGROUND, STATIC):
            where = labels[b] == cls  # (T, H, W)
            texture = np.broadcast_to(random_texture(side, rng), out[b].shape)
            out[b][where] = texture[where]
    return out


@dataclass(frozen=True)
class ImageAugment:
    """The learner's batch transforms (the ``learner.color_jitter``, ``random_conv_prob`` and
    ``paste_prob`` settings); applied to the student's images only.

    Attributes:
        color_jitter: strength of :func:`color_jitter` on every window (0: off).
        random_conv_prob: share of windows through :func:`random_convolution`.
        paste_prob: share of windows given :func:`paste_textures` (needs the batch's labels).
    """

    color_jitter: float = 0.0
    random_conv_prob: float = 0.0
    paste_prob: float = 0.0

    def __post_init__(self) -> None:
        for key in ("color_jitter", "random_conv_prob", "paste_prob"):
            if not 0.0 <= getattr(self, key) <= 1.0:
                raise ValueError(f"{key}={getattr(self, key)!r} invalid; valid: 0..1 (0: off)")

    @property
    def active(self) -> bool:
        return self.color_jitter > 0 or self.random_conv_prob > 0 or self.paste_prob > 0

    def __call__(self, batch: WindowBatch, rng: np.random.Generator) -> WindowBatch:
        """``batch`` with its images transformed (pasting, then random convolution, then jitter).

        Raises:
            ValueError: ``paste_prob > 0`` and the batch has no label maps.
        """
        images, b_size = batch.images, batch.batch_size
        if self.paste_prob > 0:
            if batch.labels is None:
                raise ValueError(
                    "paste_prob > 0 needs label maps in the batch: collect with learner.labels=true"
                )
            images = paste_textures(images, batch.labels, rng.random(b_size) < self.paste_prob, rng)
        if self.random_conv_prob > 0:
            images = random_convolution(images, rng.random(b_size) < self.random_conv_prob, rng)
        if self.color_jitter > 0:
            images = color_jitter(images, self.color_jitter, rng)
        return replace(batch, images=images)
