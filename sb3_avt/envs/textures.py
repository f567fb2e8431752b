"""Procedural textures, generated once and cached on disk as PNG files (PyBullet loads textures from files).

Each scene family has its own palettes and patterns, drawn from its own seed, so that no test scene
reuses a training texture (``tests/test_scenes.py`` checks the hashes). The ``wide_*`` families are
the training room's wide augmentation (``EnvConfig(augment=True, augment_looks="wide")``): every
pattern, and each texture a palette of its own drawn uniformly from RGB, so they cover the look of
any scene without copying one. The cache lives in
``$SB3_AVT_CACHE`` (default ``~/.cache/sb3_avt``); files are written atomically, so concurrent
workers never load a half-written PNG.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import imageio.v3 as iio
import numpy as np

TEXTURE_SIZE = 64
#: Bump when the generators change, so old caches are not reused.
TEXTURE_VERSION = 1


def cache_dir() -> Path:
    """Folder of the texture cache (``$SB3_AVT_CACHE/textures/v<version>``)."""
    root = Path(os.environ.get("SB3_AVT_CACHE", Path.home() / ".cache" / "sb3_avt"))
    return root / "textures" / f"v{TEXTURE_VERSION}"


def _checker(rng: np.random.Generator, palette: np.ndarray) -> np.ndarray:
    n = int(rng.choice([4, 8, 16]))
    c0, c1 = palette[rng.choice(len(palette), size=2, replace=False)]
    ij = np.add.outer(
        np.arange(TEXTURE_SIZE) * n // TEXTURE_SIZE, np.arange(TEXTURE_SIZE) * n // TEXTURE_SIZE
    )
    return np.where((ij % 2 == 0)[..., None], c0, c1)


def _stripes(rng: np.random.Generator, palette: np.ndarray) -> np.ndarray:
    n = int(rng.choice([3, 4, 6, 8]))
    colours = palette[rng.choice(len(palette), size=int(rng.integers(2, 4)))]
    band = (np.arange(TEXTURE_SIZE) * n // TEXTURE_SIZE) % len(colours)
    img = colours[band][:, None, :].repeat(TEXTURE_SIZE, axis=1)
    return img if rng.random() < 0.5 else img.transpose(1, 0, 2)


def _noise(rng: np.random.Generator, palette: np.ndarray) -> np.ndarray:
    base = palette[rng.integers(len(palette))]
    coarse = rng.normal(0.0, 25.0, size=(8, 8, 1))
    field = np.kron(coarse, np.ones((TEXTURE_SIZE // 8, TEXTURE_SIZE // 8, 1)))
    return base + field + rng.normal(0.0, 8.0, size=(TEXTURE_SIZE, TEXTURE_SIZE, 1))


def _planks(rng: np.random.Generator, palette: np.ndarray) -> np.ndarray:
    base = palette[rng.integers(len(palette))]
    rows = np.arange(TEXTURE_SIZE) // int(rng.choice([8, 16]))
    shade = rng.normal(0.0, 18.0, size=rows.max() + 1)[rows]
    img = base + shade[:, None, None] + rng.normal(0.0, 5.0, size=(TEXTURE_SIZE, TEXTURE_SIZE, 1))
    img[(np.arange(TEXTURE_SIZE) % 16) == 0] *= 0.6
    return img


def _bricks(rng: np.random.Generator, palette: np.ndarray) -> np.ndarray:
    brick, mortar = palette[rng.choice(len(palette), size=2, replace=False)]
    img = np.broadcast_to(brick, (TEXTURE_SIZE, TEXTURE_SIZE, 3)).astype(np.float64).copy()
    img += rng.normal(0.0, 10.0, size=(TEXTURE_SIZE, TEXTURE_SIZE, 1))
    y = np.arange(TEXTURE_SIZE)
    img[y % 8 == 0] = mortar
    for row in range(TEXTURE_SIZE // 8):
        offset = 0 if row % 2 == 0 else 8
        img[row * 8 : row * 8 + 8, (np.arange(TEXTURE_SIZE) + offset) % 16 == 0] = mortar
    return img


_PATTERNS: dict[str, Callable[[np.random.Generator, np.ndarray], np.ndarray]] = {
    "checker": _checker,
    "stripes": _stripes,
    "noise": _noise,
    "planks": _planks,
    "bricks": _bricks,
}


@dataclass(frozen=True)
class TextureFamily:
    """How one scene's textures of one kind are drawn."""

    name: str
    seed: int
    count: int
    patterns: tuple[str, ...]
    palette: tuple[tuple[int, int, int], ...]  #: empty: each texture draws its own random palette


#: Colours in the random palette of a family without a fixed one.
RANDOM_PALETTE_SIZE = 6


_WARM = ((200, 60, 50), (230, 160, 40), (240, 220, 200), (120, 40, 30), (250, 120, 90), (180, 120, 60))
_COOL = ((40, 90, 200), (60, 170, 120), (30, 40, 70), (150, 200, 230), (90, 60, 160), (20, 120, 140))
_GREY = ((90, 90, 95), (140, 140, 140), (60, 60, 65), (170, 165, 150), (110, 100, 90))
_STREET = ((70, 70, 75), (120, 110, 100), (160, 90, 70), (100, 120, 90), (190, 180, 160))
_VIVID = ((220, 30, 140), (250, 240, 30), (20, 200, 220), (130, 230, 50), (250, 250, 250), (10, 10, 10))

FAMILIES: dict[str, TextureFamily] = {
    f.name: f
    for f in (
        TextureFamily("room_floor", 11, 6, ("planks", "checker", "noise"), _WARM + _GREY),
        TextureFamily("room_wall", 12, 6, ("stripes", "noise", "checker"), _WARM + _COOL),
        TextureFamily("room_player", 13, 8, ("stripes", "checker", "noise"), _COOL + _WARM),
        TextureFamily("urban_ground", 21, 2, ("noise",), _STREET),
        TextureFamily("urban_building", 22, 4, ("bricks",), _STREET + _GREY),
        TextureFamily("urban_obstacle", 23, 3, ("stripes", "noise"), _STREET),
        TextureFamily("urban_player", 24, 4, ("checker", "stripes"), _VIVID),
        TextureFamily("parking_ground", 31, 1, ("noise",), _GREY),
        TextureFamily("parking_wall", 32, 1, ("bricks",), _GREY),
        TextureFamily("parking_car", 33, 5, ("noise",), _VIVID + _COOL),
        TextureFamily("parking_player", 34, 1, ("checker",), _VIVID),
        TextureFamily("wide_floor", 41, 32, tuple(_PATTERNS), ()),
        TextureFamily("wide_wall", 42, 32, tuple(_PATTERNS), ()),
        TextureFamily("wide_player", 43, 64, ("checker", "stripes", "noise", "bricks", "planks"), ()),
    )
}


def generate(family: TextureFamily) -> list[np.ndarray]:
    """Draw the family's images (uint8, HxWx3), deterministic in ``family.seed``."""
    rng = np.random.default_rng(family.seed)
    palette = np.asarray(family.palette, dtype=np.float64)
    images = []
    for k in range(family.count):
        pattern = _PATTERNS[family.patterns[k % len(family.patterns)]]
        if not family.palette:
            palette = rng.uniform(0.0, 255.0, size=(RANDOM_PALETTE_SIZE, 3))
        images.append(np.clip(pattern(rng, palette), 0, 255).astype(np.uint8))
    return images


def _write_atomic(path: Path, image: np.ndarray) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".png")
    os.close(fd)
    try:
        iio.imwrite(tmp, image, extension=".png")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


@cache
def texture_files(name: str) -> tuple[str, ...]:
    """PNG paths of the named family, generating them into the cache on first use."""
    if name not in FAMILIES:
        raise ValueError(f"unknown texture family {name!r}; valid: {sorted(FAMILIES)}")
    family = FAMILIES[name]
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / f"{name}_{k}.png" for k in range(family.count)]
    if not all(p.exists() for p in paths):
        for path, image in zip(paths, generate(family), strict=True):
            _write_atomic(path, image)
    return tuple(str(p) for p in paths)


def image_digest(image: np.ndarray) -> str:
    """Content hash of a texture image (used to prove scenes share no texture)."""
    return hashlib.sha1(np.ascontiguousarray(image).tobytes()).hexdigest()
