"""The paper's bounding-box controller (SPEC section 6), discretised to the 7 actions.

From a box ``(x, y, w, h)`` in pixels of a ``W x H`` image:

- the box-area error ``S_err = (w h / (W H)) / desired_area - 1`` (relative: 0 at the desired size,
  -0.5 at half of it, +1 at twice it);
- the horizontal error ``X_err = (x + w / 2) / W - desired_x``, scaled to ``[-1, 1]`` by ``W / 2``
  (positive: the box is right of the desired centre);
- ``V_lin = -P_l * S_err`` (m/s) and ``V_ang = -P_a * X_err`` (deg/s, positive = turn left, as in the
  action table), so a box bigger than desired backs the tracker off and a box on the right turns
  it right;
- the action is the nearest of the 7 in the table, after scaling linear speeds by 2 m/s and angular
  speeds by 45 deg/s (the table's largest), so both axes weigh alike.

Without a box (the passive tracker reports a failure) the controller turns in place toward the
side where the box was last seen (left when it never saw one): a passive tracker cannot re-detect,
and turning is the only move that may bring the target back under its search window.

Example:
    >>> c = BoxController(p_linear=4.0, p_angular=90.0, desired_area=0.07)
    >>> c.action((90, 40, 17, 60), (120, 120))  # about the desired size, right of centre: turn right
    5
    >>> c.action((55, 40, 10, 30), (120, 120))  # a quarter of the desired size, centred: forward
    0
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sb3_avt.envs.constants import ACTION_TABLE_DEG
from sb3_avt.measure.results import GainsFile

Box = tuple[float, float, float, float]
#: Scales of the two axes in the nearest-action search: the table's fastest linear and angular speeds.
_SCALE = np.abs(ACTION_TABLE_DEG).max(axis=0)
_TURN_LEFT, _TURN_RIGHT = 4, 5


def nearest_action(linear: float, angular_deg: float) -> int:
    """The action of the table nearest to ``(linear m/s, angular deg/s)``, axes scaled by 2 and 45.

    Ties go to the lower action id.
    """
    d = ((ACTION_TABLE_DEG - np.array([linear, angular_deg])) / _SCALE) ** 2
    return int(np.argmin(d.sum(axis=1)))


@dataclass(frozen=True)
class BoxController:
    """Gains and set-point of the bounding-box controller (see the module docstring).

    Attributes:
        p_linear: ``P_l``, m/s per unit of relative area error.
        p_angular: ``P_a``, deg/s per unit of horizontal error (``1`` = box centre at the image edge).
        desired_area: box area, as a fraction of the image, at the expected pose (2.5 m straight ahead).
        desired_x: horizontal box centre, as a fraction of the width, at the expected pose.
    """

    p_linear: float = 4.0
    p_angular: float = 90.0
    desired_area: float = 0.07
    desired_x: float = 0.5

    def __post_init__(self) -> None:
        for name in ("p_linear", "p_angular"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}={value!r} invalid; valid: a finite number >= 0")
        if not 0.0 < self.desired_area <= 1.0:
            raise ValueError(f"desired_area={self.desired_area!r} invalid; valid: in (0, 1]")
        if not 0.0 <= self.desired_x <= 1.0:
            raise ValueError(f"desired_x={self.desired_x!r} invalid; valid: in [0, 1]")

    def errors(self, box: Box, image_size: Sequence[int]) -> tuple[float, float]:
        """``(S_err, X_err)`` of a box ``(x, y, w, h)`` in an image of ``(W, H)`` pixels."""
        x, _, w, h = (float(v) for v in box)
        width, height = image_size
        s_err = (w * h / (width * height)) / self.desired_area - 1.0
        x_err = ((x + w / 2.0) / width - self.desired_x) * 2.0
        return s_err, x_err

    def speeds(self, box: Box, image_size: Sequence[int]) -> tuple[float, float]:
        """Continuous ``(V_lin m/s, V_ang deg/s)`` for a box."""
        s_err, x_err = self.errors(box, image_size)
        return -self.p_linear * s_err, -self.p_angular * x_err

    def action(self, box: Box | None, image_size: Sequence[int], last_x_err: float = 0.0) -> int:
        """The discrete action for a box; for ``None``, turn toward the side of ``last_x_err``."""
        if box is None:
            return self.search_action(last_x_err)
        return nearest_action(*self.speeds(box, image_size))

    @staticmethod
    def is_lost(score: float | None) -> bool:
        """Never: the paper's controller ignores the tracker's confidence (its rows stay as measured)."""
        return False

    @staticmethod
    def search_action(last_x_err: float) -> int:
        """Turn in place toward where the box was last seen: right for ``last_x_err > 0``, else left."""
        return _TURN_RIGHT if last_x_err > 0.0 else _TURN_LEFT

    def to_dict(self) -> dict[str, float]:
        """The fields as a JSON-ready dict."""
        return asdict(self)


def save_gains(
    path: str | Path,
    tracker: str,
    controller: Any,
    params: dict[str, Any] | None = None,
    info: dict[str, Any] | None = None,
) -> None:
    """Store one tracker's gains, OpenCV parameters and how they were found in a JSON file of all
    trackers' gains (other trackers' entries are kept); ``controller`` is a :class:`BoxController`
    or any controller with ``to_dict()`` (the follow controller)."""
    path = Path(path)
    document = GainsFile.read(path) if path.exists() else GainsFile()
    document.trackers[tracker] = {"gains": controller.to_dict(), "params": dict(params or {}), **(info or {})}
    document.write(path)


def load_gains(path: str | Path, tracker: str) -> tuple[BoxController, dict[str, Any]]:
    """The controller and OpenCV parameters tuned for ``tracker``, from a file of :func:`save_gains`.

    Raises:
        ValueError: the file does not exist or holds no gains for ``tracker``.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(
            f"no gains file {path}: run `python -m sb3_avt.baselines.tune --tracker {tracker}` first"
        )
    data = GainsFile.read(path).trackers
    if tracker not in data:
        raise ValueError(
            f"{path} has no gains for {tracker!r} (has {sorted(data)}): run "
            f"`python -m sb3_avt.baselines.tune --tracker {tracker}`"
        )
    entry = data[tracker]
    return BoxController(**entry["gains"]), dict(entry.get("params", {}))


__all__ = ["BoxController", "load_gains", "nearest_action", "save_gains"]
