"""The fixed teacher-labelled problem of the learnability tests, made here, not loaded.

Episodes of first-person-like frames: a backdrop of one random colour per episode with pixel noise,
the target as a red bar and a look-alike bar drifting across the view, labelled by a teacher that
turns towards the red bar (left / forward / right by where it stands) with entropy like the meta
tracker's, and optionally with the per-pixel label map the renderer gives (target, distractor).
A student that only learns the action frequencies stays at :func:`marginal_kl`; one that reads
where the target is gets far below it. Used by ``test_distill_learnability.py`` (the guard) and
``test_distill_perception.py`` (the dense loss); the draws are in a fixed order, so a seed makes
the same episodes in both.
"""

from __future__ import annotations

import numpy as np

from sb3_avt.distill.buffer import Episode, EpisodeBuffer, compress_frame
from sb3_avt.envs.constants import ACTION_NAMES, NUM_ACTIONS
from sb3_avt.envs.labels import DISTRACTOR, TARGET

SIDE, WINDOW = 64, 8
FORWARD, LEFT, RIGHT = (ACTION_NAMES.index(a) for a in ("forward", "left", "right"))
#: The ``cpu`` preset's student, shrunk to seconds an update.
TINY = [
    f"game.image_size={SIDE}",
    "student.conv_lstm_channels=8",
    "student.conv_lstm_kernel=3",
    "student.lstm_hidden_size=32",
    "learner.device=cpu",
]
BLUE_DECOY, ORANGE_DECOY = (40, 60, 220), (220, 110, 40)


def teacher_probs(x: float) -> np.ndarray:
    """The teacher's label for a target at horizontal position ``x`` in [0, 1] (0.5: centred)."""
    probs = np.full(NUM_ACTIONS, 0.02)
    probs[LEFT if x < 0.4 else RIGHT if x > 0.6 else FORWARD] = 0.75
    probs[FORWARD] += 0.1
    return (probs / probs.sum()).astype(np.float32)


def bar(frame: np.ndarray, labels: np.ndarray, x: float, colour: tuple[int, int, int], cls: int) -> None:
    """Draw a bar at horizontal position ``x`` into ``frame`` and its class into ``labels``."""
    centre = int(x * (SIDE - 1))
    rows, cols = slice(SIDE // 4, 3 * SIDE // 4), slice(max(centre - 5, 0), centre + 6)
    frame[rows, cols] = colour
    labels[rows, cols] = cls


def make_episode(
    rng: np.random.Generator,
    hidden: int,
    length: int = 48,
    decoy: tuple[int, int, int] = BLUE_DECOY,
    labels: bool = False,
) -> Episode:
    """One episode of ``length`` frames (with label maps when ``labels``), drawn from ``rng``."""
    noise = rng.integers(-10, 10, (SIDE, SIDE, 3))
    backdrop = np.clip(rng.integers(60, 120, 3) + noise, 0, 255).astype(np.uint8)
    target, decoy_x = rng.uniform(0.1, 0.9, 2)
    frames, maps, probs = [], [], []
    for _ in range(length):
        target = float(np.clip(target + rng.normal(0, 0.08), 0.0, 1.0))
        decoy_x = float(np.clip(decoy_x + rng.normal(0, 0.08), 0.0, 1.0))
        frame, label = backdrop.copy(), np.zeros((SIDE, SIDE), np.uint8)
        bar(frame, label, decoy_x, decoy, DISTRACTOR)
        bar(frame, label, target, (220, 40, 40), TARGET)
        frames.append(compress_frame(frame))
        if labels:
            maps.append(compress_frame(label))
        probs.append(teacher_probs(target))
    teacher = np.stack(probs)
    actions = teacher.argmax(axis=1).astype(np.int8)
    starts = np.zeros(length, bool)
    starts[0] = True
    return Episode(
        frames=frames,
        frame_shape=(SIDE, SIDE, 3),
        teacher_probs=teacher,
        actions=actions,
        student_actions=actions.copy(),
        episode_starts=starts,
        states=np.zeros((-(-length // WINDOW), 2, hidden), np.float16),
        window=WINDOW,
        labels=maps if labels else None,
    )


def marginal_kl(buffer: EpisodeBuffer) -> float:
    """KL(teacher || the teacher's mean action distribution): the action-frequency plateau."""
    probs = np.concatenate([e.teacher_probs for e in buffer.episodes]).astype(np.float64)
    marginal = probs.mean(axis=0)
    return float(np.mean(np.sum(probs * (np.log(probs) - np.log(marginal)), axis=1)))
