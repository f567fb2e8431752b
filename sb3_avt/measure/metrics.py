"""Per-episode records and the paper's metrics (SPEC section 3).

An :class:`EpisodeAccumulator` is fed the tracker's reward and info of every step of one episode and
keeps only running sums and two short rolling windows; :meth:`EpisodeAccumulator.record` then
classifies the episode:

- **success**: the episode reached the length limit and the target was seen in at least
  ``SUCCESS_SEEN`` of its last ``SUCCESS_WINDOW`` steps;
- otherwise a failure, **mislead** when the tracker's ``mislead`` flag (a distractor's score beats
  the target's by more than ``MISLEAD_MARGIN``) was set in more than half of the last
  ``MISLEAD_WINDOW`` steps, else **lost**.

:func:`summarise` turns records into AR (mean summed tracker reward), EL (mean length), SR, the
mislead and lost rates (fractions of all episodes, so ``SR + mislead + lost = 1``) and Freq
(distractors in the tracker's view per step, pooled over all steps), with standard errors of the
per-episode means.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from sb3_avt.envs.constants import MAX_STEPS, MISLEAD_WINDOW, SUCCESS_SEEN, SUCCESS_WINDOW

MISLEAD, LOST = "mislead", "lost"
FAILURE_KINDS = (MISLEAD, LOST)


@dataclass(frozen=True)
class EpisodeRecord:
    """What one evaluation episode leaves behind.

    Attributes:
        episode_return: summed tracker reward.
        length: steps taken.
        success: whether the episode counts as a success (see the module docstring).
        failure: ``"mislead"`` or ``"lost"`` for a failed episode, ``None`` for a success.
        distractors_in_view: mean number of distractors in the tracker's view per step.
        collisions: steps on which the tracker collided.
        num_distractors: distractors present in the episode.
        seed: the env seed of the episode (``None`` if unseeded).
    """

    episode_return: float
    length: int
    success: bool
    failure: str | None
    distractors_in_view: float
    collisions: int
    num_distractors: int
    seed: int | None = None

    def __post_init__(self) -> None:
        if self.success != (self.failure is None):
            raise ValueError(
                f"a success has failure=None and a failure a kind; got {self.success=}, {self.failure=}"
            )
        if self.failure is not None and self.failure not in FAILURE_KINDS:
            raise ValueError(f"unknown failure kind {self.failure!r}; valid: {list(FAILURE_KINDS)} or None")


class EpisodeAccumulator:
    """Builds an :class:`EpisodeRecord` from the tracker's per-step rewards and infos.

    Args:
        max_steps: the env's episode length limit; an episode shorter than this is never a success.
        seed: stored in the record.
    """

    def __init__(self, max_steps: int = MAX_STEPS, seed: int | None = None) -> None:
        self.max_steps = max_steps
        self.seed = seed
        self.episode_return = 0.0
        self.length = 0
        self.in_view = 0
        self.collisions = 0
        self.num_distractors = 0
        self._seen: deque[bool] = deque(maxlen=SUCCESS_WINDOW)
        self._mislead: deque[bool] = deque(maxlen=MISLEAD_WINDOW)

    def add(self, reward: float, info: Mapping[str, Any]) -> None:
        """Account for one step: the tracker's reward and info returned by ``env.step``."""
        self.episode_return += float(reward)
        self.length += 1
        self.in_view += int(info["distractors_in_view"])
        self.collisions += bool(info["collision"])
        self.num_distractors = int(info["num_distractors"])
        self._seen.append(bool(info["target_visible"]))
        self._mislead.append(bool(info["mislead"]))

    @property
    def success(self) -> bool:
        """Whether the episode so far would count as a success if it ended now."""
        return self.length >= self.max_steps and sum(self._seen) >= SUCCESS_SEEN

    def record(self) -> EpisodeRecord:
        """The record of the episode (call once it has ended)."""
        if self.length == 0:
            raise ValueError("no step was added: an episode needs at least one step to be recorded")
        success = self.success
        failure = None
        if not success:
            # A window shorter than MISLEAD_WINDOW (max_steps < 50) is judged on the steps it has.
            failure = MISLEAD if 2 * sum(self._mislead) > len(self._mislead) else LOST
        return EpisodeRecord(
            episode_return=self.episode_return,
            length=self.length,
            success=success,
            failure=failure,
            distractors_in_view=self.in_view / self.length,
            collisions=self.collisions,
            num_distractors=self.num_distractors,
            seed=self.seed,
        )


def record_episode(
    rewards: Sequence[float],
    infos: Sequence[Mapping[str, Any]],
    max_steps: int = MAX_STEPS,
    seed: int | None = None,
) -> EpisodeRecord:
    """The record of a whole episode given as lists of the tracker's step rewards and infos."""
    if len(rewards) != len(infos):
        raise ValueError(f"rewards and infos differ in length ({len(rewards)} vs {len(infos)})")
    acc = EpisodeAccumulator(max_steps, seed)
    for r, info in zip(rewards, infos, strict=True):
        acc.add(r, info)
    return acc.record()


def mean_se(values: Sequence[float]) -> tuple[float, float | None]:
    """Mean and standard error (``None`` for fewer than two values)."""
    n = len(values)
    mean = math.fsum(values) / n
    if n < 2:
        return mean, None
    var = math.fsum((v - mean) ** 2 for v in values) / (n - 1)
    return mean, math.sqrt(var / n)


def summarise(records: Sequence[EpisodeRecord]) -> dict[str, float | int | None]:
    """The metrics of a set of episodes.

    Returns:
        ``episodes``; ``AR``, ``EL``, ``SR``, ``mislead``, ``lost`` and their standard errors
        ``*_se`` (``None`` for a single episode); ``Freq`` (distractors in view per step, pooled over
        all steps); ``collisions`` (tracker collisions per episode).
    """
    if not records:
        raise ValueError("summarise() needs at least one episode record")
    out: dict[str, float | int | None] = {"episodes": len(records)}
    columns = {
        "AR": [r.episode_return for r in records],
        "EL": [float(r.length) for r in records],
        "SR": [float(r.success) for r in records],
        MISLEAD: [float(r.failure == MISLEAD) for r in records],
        LOST: [float(r.failure == LOST) for r in records],
    }
    for name, values in columns.items():
        out[name], out[f"{name}_se"] = mean_se(values)
    steps = sum(r.length for r in records)
    out["Freq"] = math.fsum(r.distractors_in_view * r.length for r in records) / steps
    out["collisions"] = sum(r.collisions for r in records) / len(records)
    return out


__all__ = [
    "FAILURE_KINDS",
    "LOST",
    "MISLEAD",
    "EpisodeAccumulator",
    "EpisodeRecord",
    "record_episode",
    "summarise",
]
