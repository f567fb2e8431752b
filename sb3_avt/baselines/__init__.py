"""Baselines of the paper.

- Two-stage (``box_controller.py``, ``two_stage.py``, ``tune.py``): passive OpenCV trackers (CSRT,
  KCF, MIL) initialised with the target's true first box and driven by the bounding-box
  controller; exported here (``TwoStageTrackers``: one per game, for games run side by side).
- Issue 40 (``nanotrack.py``, ``follow_controller.py``, ``tune_follow.py``): the deep Siamese
  NanoTrack (ONNX weights read from a folder, never shipped), a controller that also keeps the
  distance (read from the box height), and the privileged ``"oracle"`` box source (the true box
  from the segmentation every step), all through ``TwoStageTracker``.
- End-to-end visual RL (``visual_rl.py``): SARL, AD-VAT and their ``+`` variants.
- The privileged follower (``follower.py``): a hand-written controller that reads the grounded
  state, for scale (and the curriculum's fixed tracker).

Example:
    >>> from sb3_avt.baselines import TwoStageTracker, load_gains
    >>> controller, params = load_gains("results/baselines/gains.json", "csrt")  # doctest: +SKIP
    >>> tracker = TwoStageTracker("csrt", controller, params)  # doctest: +SKIP
"""

from sb3_avt.baselines.box_controller import BoxController, load_gains, nearest_action, save_gains
from sb3_avt.baselines.follow_controller import FollowController, load_follow_controller
from sb3_avt.baselines.two_stage import (
    PASSIVE_TRACKERS,
    TwoStageTracker,
    TwoStageTrackers,
    make_passive_tracker,
)

__all__ = [
    "PASSIVE_TRACKERS",
    "BoxController",
    "FollowController",
    "TwoStageTracker",
    "TwoStageTrackers",
    "load_follow_controller",
    "load_gains",
    "make_passive_tracker",
    "nearest_action",
    "save_gains",
]
