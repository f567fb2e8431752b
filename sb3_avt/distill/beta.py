"""DAgger's beta schedules: the probability that the teacher's action is executed instead of the student's.

A schedule is a callable of a non-negative step counter (the trainer passes the number of env steps
collected so far; DAgger rounds or learner updates work the same way) that returns beta in
``[0, 1]``, as in the ``imitation`` library's ``BetaSchedule``. At each step a sampler executes the
teacher's sampled action with probability beta, else the student's sampled action; the teacher
labels every step either way. The SPEC (section 5) runs the student: beta 0 throughout.

Example:
    >>> schedule = LinearBeta(start=1.0, end=0.0, steps=100_000)
    >>> schedule(0), schedule(50_000), schedule(10**9)
    (1.0, 0.5, 0.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable


@runtime_checkable
class BetaSchedule(Protocol):
    """``beta = schedule(step)``, in ``[0, 1]``."""

    def __call__(self, step: int) -> float: ...


def _check_probability(name: str, value: float) -> None:
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"beta {name}={value!r} invalid; valid: a probability in [0, 1]")


def _check_step(step: int) -> None:
    if step < 0:
        raise ValueError(f"beta schedules take a step >= 0, got {step}")


@dataclass(frozen=True)
class ConstantBeta:
    """The same beta at every step (0: always the student, the SPEC; 1: behavioural cloning)."""

    beta: float = 0.0

    def __post_init__(self) -> None:
        _check_probability("beta", self.beta)

    def __call__(self, step: int) -> float:
        _check_step(step)
        return self.beta


@dataclass(frozen=True)
class LinearBeta:
    """From ``start`` to ``end`` linearly over ``steps``, then ``end`` (imitation's ``LinearBetaSchedule``
    is ``start=1, end=0``)."""

    start: float = 1.0
    end: float = 0.0
    steps: int = 100_000

    def __post_init__(self) -> None:
        _check_probability("start", self.start)
        _check_probability("end", self.end)
        if self.steps < 1:
            raise ValueError(f"beta steps={self.steps!r} invalid; valid: a positive int")

    def __call__(self, step: int) -> float:
        _check_step(step)
        fraction = min(step / self.steps, 1.0)
        return self.start + (self.end - self.start) * fraction


@dataclass(frozen=True)
class ExponentialBeta:
    """``start * decay ** (step / steps)``, never below ``end`` (imitation's ``ExponentialBetaSchedule``
    is ``start=1, steps=1`` with the step counting rounds)."""

    start: float = 1.0
    decay: float = 0.5
    steps: int = 100_000
    end: float = 0.0

    def __post_init__(self) -> None:
        _check_probability("start", self.start)
        _check_probability("end", self.end)
        if not 0.0 < self.decay <= 1.0 or self.steps < 1:
            raise ValueError(
                f"beta decay={self.decay!r} (valid: 0 < decay <= 1) or steps={self.steps!r} "
                "(valid: a positive int) invalid"
            )

    def __call__(self, step: int) -> float:
        _check_step(step)
        return max(self.end, self.start * math.pow(self.decay, step / self.steps))


@dataclass(frozen=True)
class HeldBeta:
    """``start`` for the first ``hold`` steps, then ``schedule(step - hold)``: behaviour cloning
    (``start=1``: the teacher drives) before a DAgger schedule."""

    schedule: BetaSchedule
    hold: int
    start: float = 1.0

    def __post_init__(self) -> None:
        _check_probability("start", self.start)
        if self.hold < 0:
            raise ValueError(f"beta hold={self.hold!r} invalid; valid: an int >= 0")

    def __call__(self, step: int) -> float:
        _check_step(step)
        return self.start if step < self.hold else self.schedule(step - self.hold)


def make_beta(
    kind: str, start: float, end: float = 0.0, steps: int = 100_000, decay: float = 0.5, hold: int = 0
) -> BetaSchedule:
    """The schedule of a :class:`~sb3_avt.distill.config.BetaConfig`'s fields.

    Raises:
        ValueError: an unknown ``kind`` or out-of-range values.
    """
    if kind == "constant":
        schedule: BetaSchedule = ConstantBeta(start)
    elif kind == "linear":
        schedule = LinearBeta(start, end, steps)
    elif kind == "exponential":
        schedule = ExponentialBeta(start, decay, steps, end)
    else:
        raise ValueError(f"unknown beta kind {kind!r}; valid: 'constant', 'linear', 'exponential'")
    return HeldBeta(schedule, hold, start) if hold else schedule
