"""Per-pixel label maps of the tracker's view, from the renderer's body-id segmentation.

Training data only (issue 38): the DAgger sampler stores one with every frame so that the student's
learner can add a dense perception loss and paste textures on the background. No observation space,
evaluation or ``predict`` path carries it; a tracker never sees it.

Classes (``uint8``):

=====  ==============  ==========================================================
value  name            pixels
=====  ==============  ==========================================================
0      ``background``  nothing (sky), the floor, the tracker's own body
1      ``static``      walls, the scene's obstacles, random obstacles, any other body
2      ``target``      the target (player 1)
3      ``distractor``  the present distractors (players 2 ..)
=====  ==============  ==========================================================
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

BACKGROUND, STATIC, TARGET, DISTRACTOR = 0, 1, 2, 3
LABEL_NAMES: tuple[str, ...] = ("background", "static", "target", "distractor")


def label_lookup(floor: int, players: Sequence[int], active: int, num_bodies: int) -> np.ndarray:
    """The table ``lut[body_id + 1] -> class`` (index 0 is PyBullet's "no body", ``-1``).

    Args:
        floor: the floor's body id.
        players: the players' body ids, tracker first, then the target and the distractors.
        active: players present this episode (tracker and target included).
        num_bodies: one more than the largest body id the renderer can report.

    Raises:
        ValueError: ``active`` outside ``2..len(players)``.
    """
    if not 2 <= active <= len(players):
        raise ValueError(f"active={active!r} invalid; valid: 2..{len(players)} (tracker and target present)")
    lut = np.full(num_bodies + 1, STATIC, dtype=np.uint8)
    lut[[0, floor + 1, players[0] + 1]] = BACKGROUND
    lut[[p + 1 for p in players[active:]]] = BACKGROUND  # parked away; never in view
    lut[players[1] + 1] = TARGET
    lut[[p + 1 for p in players[2:active]]] = DISTRACTOR
    return lut


def label_map(segmentation: np.ndarray, lut: np.ndarray) -> np.ndarray:
    """``(H, W)`` uint8 classes of a body-id mask (``World.render(pose, segmentation=True)[1]``)."""
    return lut[segmentation + 1]
