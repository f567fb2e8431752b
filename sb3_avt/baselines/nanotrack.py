"""NanoTrack v2, a deep Siamese single-object tracker, as OpenCV's ``cv2.TrackerNano``.

NanoTrack (a lightweight SiamBAN / LightTrack-style tracker trained on GOT-10k, Apache-2.0) is two
ONNX files that this package never ships: it reads them from a folder, found in this order:

1. the folder given by the caller (``--nanotrack-weights DIR`` at the command line);
2. the environment variable :data:`WEIGHTS_ENV` (``SB3_AVT_NANOTRACK``);
3. ``../shared/third_party/nanotrack`` beside the checkout (or beside the working directory),
   where it exists.

A user without them fetches the two files :data:`WEIGHT_FILES` from :data:`SOURCE`.

Example:
    >>> tracker = make_nanotrack()  # doctest: +SKIP
    >>> tracker.init(image_bgr, (50, 40, 15, 40)); ok, box = tracker.update(next_image_bgr)  # doctest: +SKIP
    >>> tracker.getTrackingScore()  # confidence in [0, 1] of the last update  # doctest: +SKIP
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import cv2

#: The environment variable naming the weights folder.
WEIGHTS_ENV = "SB3_AVT_NANOTRACK"
#: ``cv2.TrackerNano_Params`` field -> file name in the weights folder.
WEIGHT_FILES = {"backbone": "nanotrack_backbone_sim.onnx", "neckhead": "nanotrack_head_sim.onnx"}
#: Where the files come from.
SOURCE = (
    "github.com/HonglinChu/SiamTrackers, commit 248663fde6bf7c40190cf10ee396d5662919ecd3, "
    "folder NanoTrack/models/nanotrackv2/"
)
_SHARED = Path("..") / "shared" / "third_party" / "nanotrack"


def default_weights_dir() -> Path | None:
    """``../shared/third_party/nanotrack`` beside the checkout or the working directory, if it exists."""
    checkout = Path(__file__).resolve().parents[2]
    for base in (checkout, Path.cwd()):
        candidate = (base / _SHARED).resolve()
        if candidate.is_dir():
            return candidate
    return None


def resolve_weights_dir(folder: str | Path | None = None) -> Path:
    """The NanoTrack weights folder: ``folder``, else ``$SB3_AVT_NANOTRACK``, else the shared default.

    Raises:
        ValueError: one line naming the folder looked at (or that none was found) and how to get the files.
    """
    chosen = folder if folder is not None else os.environ.get(WEIGHTS_ENV) or default_weights_dir()
    if chosen is None:
        where = (
            f"no weights folder given (--nanotrack-weights DIR or ${WEIGHTS_ENV}) and no {_SHARED.as_posix()}"
        )
    else:
        path = Path(chosen)
        missing = [name for name in WEIGHT_FILES.values() if not (path / name).is_file()]
        if not missing:
            return path
        where = f"NanoTrack weights folder {path} lacks {', '.join(missing)}"
    files = " and ".join(WEIGHT_FILES.values())
    raise ValueError(
        f"{where}: put {files} in a folder and pass --nanotrack-weights DIR or set {WEIGHTS_ENV}=DIR "
        f"(the files: NanoTrack v2 from {SOURCE})"
    )


def make_nanotrack(folder: str | Path | None = None) -> Any:
    """A fresh ``cv2.TrackerNano`` reading its two ONNX files from :func:`resolve_weights_dir`.

    Raises:
        ValueError: the weights are missing (see :func:`resolve_weights_dir`).
    """
    path = resolve_weights_dir(folder)
    params = cv2.TrackerNano_Params()
    for field, name in WEIGHT_FILES.items():
        setattr(params, field, str(path / name))
    return cv2.TrackerNano_create(params)


__all__ = [
    "SOURCE",
    "WEIGHTS_ENV",
    "WEIGHT_FILES",
    "default_weights_dir",
    "make_nanotrack",
    "resolve_weights_dir",
]
