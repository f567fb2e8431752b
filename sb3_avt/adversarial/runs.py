"""The adversarial test's runs: the payload written to ``adversarial.json``.

:func:`run_trackers` runs every seed of each frozen tracker (:func:`~sb3_avt.adversarial.trainer.run_seeds`)
and rewrites the payload after each seed, so an interrupted run keeps what it finished;
:func:`combine`
merges the payloads of several runs of one config and pool into one (for one plot);
:func:`sb3_avt.reporting.adversarial_readme.write_report` renders ``README.md`` and ``adversarial.png``.
``python -m sb3_avt.adversarial_test`` parses the command line and calls these.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm.auto import tqdm

from sb3_avt.adversarial.config import AdversarialConfig
from sb3_avt.adversarial.curves import (
    AdversarialCurve,
    aggregate,
    curve_grid,
)
from sb3_avt.adversarial.trainer import run_seeds
from sb3_avt.common.config_io import git_revision, to_dict
from sb3_avt.evaluation.trackers import ResolvedTracker
from sb3_avt.measure.results import FORMAT_VERSION, AdversarialFile
from sb3_avt.pool.zoo import Zoo

if TYPE_CHECKING:
    from sb3_avt.adversarial.ray_tasks import RaySeedTasks

__all__ = ["PLOT", "REPORT", "RESULTS", "combine", "new_payload", "run_trackers"]

RESULTS, PLOT, REPORT = "adversarial.json", "adversarial.png", "README.md"


def _success(curves: list[AdversarialCurve], config: AdversarialConfig) -> dict[str, float | None]:
    """Success rate of the evaluation episodes before and after learning, pooled over seeds."""
    pairs = [(x, s) for c in curves for x, s in zip(c.interactions, c.success, strict=True)]
    start = [s for x, s in pairs if x == 0]
    final = [s for x, s in pairs if x == config.interactions]
    return {
        "start": float(np.mean(start)) if start else None,
        "final": float(np.mean(final)) if final else None,
    }


def _tracker_result(
    tracker: ResolvedTracker, curves: list[AdversarialCurve], config: AdversarialConfig
) -> dict:
    result: dict[str, Any] = {
        "description": tracker.description,
        "observation": tracker.view.observation,
        "curves": [c.to_dict() for c in curves],
    }
    if curves:
        summary = aggregate(curves, curve_grid(config.interactions, config.eval_every))
        wall = sum(c.wall_s for c in curves)
        result.update(
            summary=summary.to_dict(),
            table=summary.table_row(),
            success=_success(curves, config),
            interactions_per_s=config.interactions * len(curves) / wall if wall > 0 else None,
        )
    return result


class _Saver:
    """Keeps each tracker's finished seeds and rewrites the payload at ``out`` after each one."""

    def __init__(
        self, trackers: Mapping[str, ResolvedTracker], config: AdversarialConfig, payload: dict, out: Path
    ) -> None:
        self.trackers, self.config, self.payload, self.out = trackers, config, payload, out
        self.curves: dict[str, list[AdversarialCurve]] = {label: [] for label in trackers}

    def save(self, label: str, curve: AdversarialCurve) -> None:
        curves = self.curves[label]
        curves.append(curve)
        curves.sort(key=lambda c: self.config.seeds.index(c.seed))  # Ray tasks finish in any order
        done = {k: _tracker_result(self.trackers[k], c, self.config) for k, c in self.curves.items() if c}
        self.payload["trackers"] = {  # in the trackers' order, whichever finished first
            **{k: v for k, v in self.payload["trackers"].items() if k not in done},
            **done,
        }
        AdversarialFile.of(self.payload).write(self.out / RESULTS)


def combine(folders: list[Path], command: str) -> dict[str, Any]:
    """One payload of the trackers of several runs' ``adversarial.json`` (for one plot).

    Raises:
        ValueError: a folder without results, runs of different configs or pools, or one tracker
            label in two runs.
    """
    payloads = []
    for folder in folders:
        path = folder / RESULTS
        if not path.is_file():
            raise ValueError(
                f"{folder}: no {RESULTS}; valid: folders written by python -m sb3_avt.adversarial_test"
            )
        payloads.append(AdversarialFile.read(path).to_dict())
    first = payloads[0]
    trackers: dict[str, Any] = {}
    for folder, payload in zip(folders, payloads, strict=True):
        if payload["config"] != first["config"] or payload["zoo"] != first["zoo"]:
            raise ValueError(
                f"{folder} ran another config or pool than {folders[0]}: their curves do not compare"
            )
        clash = sorted(set(trackers) & set(payload["trackers"]))
        if clash:
            raise ValueError(f"{folder}: tracker {clash[0]!r} is in two of the runs")
        trackers.update(payload["trackers"])
    return {
        **first,
        "command": command,
        "git_revision": git_revision(),
        "combined_from": [
            {"folder": str(f), "command": p["command"], "git_revision": p["git_revision"]}
            for f, p in zip(folders, payloads, strict=True)
        ],
        "trackers": trackers,
    }


def new_payload(command: str, zoo: str, config: AdversarialConfig) -> dict[str, Any]:
    """An empty results payload of one run (``trackers`` filled by :func:`run_trackers`)."""
    return {
        "format_version": FORMAT_VERSION,
        "kind": AdversarialFile.KIND,
        "command": command,
        "git_revision": git_revision(),
        "zoo": zoo,
        "config": to_dict(config),
        "trackers": {},
    }


def run_trackers(
    trackers: Mapping[str, ResolvedTracker],
    zoo: Zoo,
    config: AdversarialConfig,
    payload: dict[str, Any],
    out: Path,
    progress: bool = True,
    seed_tasks: RaySeedTasks | None = None,
) -> dict[str, Any]:
    """Every seed of every tracker, ``payload`` written to ``out`` after each; returns the payload.

    ``seed_tasks``: run the seeds as Ray tasks, all at once, instead of one after another here
    (the trackers are sent as their :attr:`~ResolvedTracker.spec`); the files are written here.
    """
    out.mkdir(parents=True, exist_ok=True)
    saver = _Saver(trackers, config, payload, out)
    if seed_tasks is not None:
        specs = {label: tracker.spec for label, tracker in trackers.items()}
        unsendable = [label for label, spec in specs.items() if spec is None]
        if unsendable:
            raise ValueError(f"tracker {unsendable[0]!r} has no spec: give trackers from resolve_tracker")
        total = len(trackers) * len(config.seeds)
        with tqdm(total=total, desc="adversarial seeds (Ray)", unit="seed", disable=not progress) as bar:
            for label, curve in seed_tasks.run(specs, config):
                saver.save(label, curve)
                bar.update()
        return payload
    for label, tracker in trackers.items():
        run_seeds(
            tracker.make,
            zoo,
            config,
            tracker.view,
            progress=progress,
            desc=label,
            on_curve=lambda curve, label=label: saver.save(label, curve),
        )
    return payload
