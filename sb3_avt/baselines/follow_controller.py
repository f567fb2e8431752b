"""A box controller that follows the target's distance as well as its bearing (issue 40).

The paper's controller (:class:`~sb3_avt.baselines.box_controller.BoxController`) keeps the box's
*area* at a set-point; with OpenCV's trackers, whose box keeps its first size, it was tuned to
``P_l = 0`` and only pans. This one reads the distance from the box's *height*, which does not
change with the target's heading (the width halves from the front to the side): a player of
box height ``h`` (a fraction of the image height) stands about ``rho = 2.5 m * h* / h`` away, where
``h*`` is the height of the true box 2.5 m straight ahead (the reward's expected pose,
:func:`~sb3_avt.baselines.tune.calibrate_boxes`). Then

- ``V_lin = P_d * (rho - 2.5)`` (m/s: forward when too far, backward when too near);
- ``V_ang = -P_a * X_err`` (deg/s; ``X_err`` as the paper's controller, ``1`` at the image edge);
- the action is the nearest of the 7 (:func:`~sb3_avt.baselines.box_controller.nearest_action`).

A box whose tracker reports a confidence below ``lost_score`` (NanoTrack's score; the OpenCV
trackers report none) counts as lost: the controller turns toward where it was last seen, as for a
failure.

Example:
    >>> c = FollowController(p_distance=1.0, p_angular=90.0, desired_height=0.4)
    >>> c.action((55, 48, 10, 24), (120, 120))  # half the set-point height (5 m away), centred: forward
    0
    >>> c.action((45, 0, 30, 96), (120, 120))  # twice the height (1.25 m away): back off
    1
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from sb3_avt.baselines.box_controller import Box, BoxController, nearest_action
from sb3_avt.envs.constants import RHO_STAR
from sb3_avt.measure.results import GainsFile

#: The key of the follow controller's entry in its gains file (one controller for every tracker).
FOLLOW = "follow"
DEFAULT_FOLLOW_GAINS = Path("results/baselines/follow_gains.json")


@dataclass(frozen=True)
class FollowController:
    """Gains and set-point of the distance-following controller (see the module docstring).

    Attributes:
        p_distance: ``P_d``, m/s per metre of distance error.
        p_angular: ``P_a``, deg/s per unit of horizontal error.
        desired_height: box height, as a fraction of the image height, 2.5 m straight ahead.
        desired_x: horizontal box centre, as a fraction of the width, at the expected pose.
        lost_score: a box of a lower tracker confidence counts as lost (``0``: never).
    """

    p_distance: float = 1.0
    p_angular: float = 180.0
    desired_height: float = 0.4
    desired_x: float = 0.5
    lost_score: float = 0.0

    def __post_init__(self) -> None:
        for name in ("p_distance", "p_angular"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (
                isinstance(value, int | float) and math.isfinite(value) and value >= 0
            ):
                raise ValueError(f"{name}={value!r} invalid; valid: a finite number >= 0")
        if not 0.0 < self.desired_height <= 1.0:
            raise ValueError(f"desired_height={self.desired_height!r} invalid; valid: in (0, 1]")
        if not 0.0 <= self.desired_x <= 1.0:
            raise ValueError(f"desired_x={self.desired_x!r} invalid; valid: in [0, 1]")
        if not 0.0 <= self.lost_score <= 1.0:
            raise ValueError(f"lost_score={self.lost_score!r} invalid; valid: in [0, 1]")

    def distance(self, box: Box, image_size: Sequence[int]) -> float:
        """The target's distance (m) read from the box height: ``2.5 * desired_height / (h / H)``."""
        h = max(float(box[3]), 1.0) / image_size[1]
        return RHO_STAR * self.desired_height / h

    def errors(self, box: Box, image_size: Sequence[int]) -> tuple[float, float]:
        """``(distance error m, X_err)``: positive when too far, and when the box is right of the set-point."""
        x, _, w, _ = (float(v) for v in box)
        x_err = ((x + w / 2.0) / image_size[0] - self.desired_x) * 2.0
        return self.distance(box, image_size) - RHO_STAR, x_err

    def speeds(self, box: Box, image_size: Sequence[int]) -> tuple[float, float]:
        """Continuous ``(V_lin m/s, V_ang deg/s)`` for a box."""
        d_err, x_err = self.errors(box, image_size)
        return self.p_distance * d_err, -self.p_angular * x_err

    def is_lost(self, score: float | None) -> bool:
        """Whether a box of confidence ``score`` counts as lost (``None``: the tracker gives no score)."""
        return score is not None and score < self.lost_score

    def action(self, box: Box | None, image_size: Sequence[int], last_x_err: float = 0.0) -> int:
        """The discrete action for a box; for ``None``, turn toward the side of ``last_x_err``."""
        if box is None:
            return BoxController.search_action(last_x_err)
        return nearest_action(*self.speeds(box, image_size))

    def to_dict(self) -> dict[str, float]:
        """The fields as a JSON-ready dict."""
        return asdict(self)


def load_follow_controller(path: str | Path = DEFAULT_FOLLOW_GAINS) -> FollowController:
    """The tuned follow controller stored by ``python -m sb3_avt.baselines.tune_follow``.

    Raises:
        ValueError: the file does not exist or holds no follow controller.
    """
    path = Path(path)
    hint = f"run `python -m sb3_avt.baselines.tune_follow --out {path}` first"
    if not path.is_file():
        raise ValueError(f"no follow-controller gains file {path}: {hint}")
    trackers = GainsFile.read(path).trackers
    if FOLLOW not in trackers:
        raise ValueError(f"{path} has no {FOLLOW!r} entry (has {sorted(trackers)}): {hint}")
    return FollowController(**trackers[FOLLOW]["gains"])


__all__ = ["DEFAULT_FOLLOW_GAINS", "FOLLOW", "FollowController", "load_follow_controller"]
