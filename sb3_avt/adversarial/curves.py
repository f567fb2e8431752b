"""Reward curves of the adversarial test: one seed's episodes, their grid, mean and SEM over seeds.

:class:`AdversarialCurve` holds what one seed of :class:`~sb3_avt.adversarial.trainer.AdversarialTest`
recorded. :func:`aggregate` puts the curves of several seeds on a common grid of interactions
(:func:`curve_grid`, :func:`bin_curve`) and takes the mean and the standard error of the mean over
seeds per point (:func:`sb3_avt.reporting.adversarial_readme.plot_adversarial` draws them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from sb3_avt.measure.metrics import mean_se


@dataclass
class AdversarialCurve:
    """One seed's run: the tracker's episode returns against the adversaries' learning interactions.

    Attributes:
        seed: the run's seed.
        interactions: the adversaries' learning interactions at the evaluation each episode belongs
            to (0, ``eval_every``, ..., ``interactions``), non-decreasing.
        returns: the tracker's return in each evaluation episode.
        success: whether each evaluation episode was a success.
        train_interactions: learning interactions when each episode played during learning ended.
        train_returns: the tracker's return in each of those episodes.
        phases: ``{"role", "start", "end"}`` per learning phase, in interactions.
        init: pool steps of the snapshots the target and distractors started from.
        wall_s: seconds spent learning (evaluations excluded).
        eval_s: seconds spent in the evaluations.
    """

    seed: int
    interactions: list[int] = field(default_factory=list)
    returns: list[float] = field(default_factory=list)
    success: list[bool] = field(default_factory=list)
    train_interactions: list[int] = field(default_factory=list)
    train_returns: list[float] = field(default_factory=list)
    phases: list[dict[str, Any]] = field(default_factory=list)
    init: dict[str, int] = field(default_factory=dict)
    wall_s: float = 0.0
    eval_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (see :meth:`from_dict`)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> AdversarialCurve:
        """The inverse of :meth:`to_dict`."""
        return cls(**dict(data))


def curve_grid(interactions: int, every: int) -> np.ndarray:
    """``[0, every, 2 every, ..., interactions]``: the curve's evaluation points (and bin edges)."""
    if interactions < 1 or every < 1:
        raise ValueError(f"interactions={interactions} and every={every} must be positive ints")
    edges = np.arange(every, interactions, every, dtype=np.int64)
    return np.concatenate([[0], edges, [interactions]]).astype(np.int64)


def bin_curve(curve: AdversarialCurve, grid: Sequence[int] | np.ndarray, train: bool = False) -> np.ndarray:
    """The mean episode return per grid point (``NaN`` where there is no episode).

    Point 0 averages the episodes at interaction 0; point ``k`` the episodes at interactions in
    ``(grid[k-1], grid[k]]``, so evaluation episodes (recorded at the grid points themselves) land on
    their own point. ``train=True`` bins the episodes played during learning instead.
    """
    grid = np.asarray(grid)
    if grid.ndim != 1 or len(grid) < 1 or grid[0] != 0 or np.any(np.diff(grid) <= 0):
        raise ValueError(f"grid must start at 0 and increase strictly, got {grid.tolist()}")
    x = np.asarray(curve.train_interactions if train else curve.interactions, dtype=np.int64)
    y = np.asarray(curve.train_returns if train else curve.returns, dtype=np.float64)
    if len(x) != len(y):
        raise ValueError(f"curve of seed {curve.seed}: {len(x)} interactions but {len(y)} returns")
    out = np.full(len(grid), np.nan)
    bins = np.searchsorted(grid, x, side="left")  # x == 0 -> 0; grid[k-1] < x <= grid[k] -> k
    for k in range(len(grid)):
        mine = y[bins == k]
        if len(mine):
            out[k] = mine.mean()
    return out


def mean_sem(values: Sequence[float] | np.ndarray) -> tuple[float, float, int]:
    """Mean, standard error of the mean (``std(ddof=1) / sqrt(n)``) and ``n`` of the non-NaN values.

    The SEM is ``NaN`` for fewer than two values, the mean for none.
    """
    v = np.asarray(values, dtype=np.float64)
    v = [float(x) for x in v[~np.isnan(v)]]
    if not v:
        return math.nan, math.nan, 0
    mean, sem = mean_se(v)  # the one mean and standard error of the project (measure.metrics)
    return mean, math.nan if sem is None else sem, len(v)


@dataclass
class CurveSummary:
    """Curves of several seeds on one grid: ``per_seed[s, k]``, and mean, SEM and count per point."""

    grid: np.ndarray
    per_seed: np.ndarray
    mean: np.ndarray
    sem: np.ndarray
    n: np.ndarray

    def endpoint(self, which: str) -> np.ndarray:
        """Each seed's ``"start"`` (point 0) or ``"final"`` (its last non-NaN point) return."""
        if which == "start":
            return self.per_seed[:, 0].copy()
        if which != "final":
            raise ValueError(f"which={which!r} invalid; valid: 'start', 'final'")
        out = np.full(len(self.per_seed), np.nan)
        for s, row in enumerate(self.per_seed):
            ok = np.flatnonzero(~np.isnan(row[1:]))
            if len(ok):
                out[s] = row[1 + ok[-1]]
        return out

    def table_row(self) -> dict[str, dict[str, float | int | None]]:
        """Start and final reward and their paired drop (start - final), each as mean, SEM and n.

        Undefined values (no episode, or an SEM of one seed) are ``None``, so the row is plain JSON.
        """
        start, final = self.endpoint("start"), self.endpoint("final")
        row = {}
        for name, values in (("start", start), ("final", final), ("drop", start - final)):
            mean, sem, n = mean_sem(values)
            row[name] = {"mean": _finite(mean), "sem": _finite(sem), "n": n}
        return row

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (``NaN`` as ``None``), see :meth:`from_dict`."""
        return {
            "grid": self.grid.tolist(),
            "mean": _nan_to_none(self.mean),
            "sem": _nan_to_none(self.sem),
            "n": self.n.tolist(),
            "per_seed": [_nan_to_none(row) for row in self.per_seed],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> CurveSummary:
        """The inverse of :meth:`to_dict`."""

        def floats(values: Sequence[float | None]) -> np.ndarray:
            return np.array([math.nan if v is None else v for v in values], dtype=np.float64)

        return cls(
            grid=np.asarray(data["grid"], dtype=np.int64),
            per_seed=np.stack([floats(row) for row in data["per_seed"]]),
            mean=floats(data["mean"]),
            sem=floats(data["sem"]),
            n=np.asarray(data["n"], dtype=np.int64),
        )


def _finite(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def _nan_to_none(values: np.ndarray) -> list[float | None]:
    return [_finite(v) for v in values]


def aggregate(curves: Sequence[AdversarialCurve], grid: Sequence[int] | np.ndarray) -> CurveSummary:
    """Bin every seed's curve onto ``grid`` and take the mean and SEM over seeds per point.

    Each seed counts once per point (the mean of its episodes in that bin), so the SEM is over seeds,
    as the paper's reward curves are.
    """
    if not curves:
        raise ValueError("aggregate() needs at least one curve")
    grid = np.asarray(grid, dtype=np.int64)
    per_seed = np.stack([bin_curve(c, grid) for c in curves])
    stats = [mean_sem(per_seed[:, k]) for k in range(len(grid))]
    return CurveSummary(
        grid=grid,
        per_seed=per_seed,
        mean=np.array([s[0] for s in stats]),
        sem=np.array([s[1] for s in stats]),
        n=np.array([s[2] for s in stats], dtype=np.int64),
    )


__all__ = [
    "AdversarialCurve",
    "CurveSummary",
    "aggregate",
    "bin_curve",
    "curve_grid",
    "mean_sem",
]
