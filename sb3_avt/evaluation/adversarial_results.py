"""The adversarial test's results: the payload written to ``adversarial.json``, its README and plot.

:func:`run_trackers` runs every seed of each frozen tracker (:func:`~sb3_avt.evaluation.adversarial.run_seeds`)
and rewrites the payload after each seed, so an interrupted run keeps what it finished;
:func:`write_report` renders ``README.md`` and ``adversarial.png`` from a payload; :func:`combine`
merges the payloads of several runs of one config and pool into one (for one plot).
``python -m sb3_avt.adversarial_test`` parses the command line and calls these.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm.auto import tqdm

from sb3_avt.common.config_io import git_revision, to_dict, write_atomic
from sb3_avt.common.tables import value_se
from sb3_avt.evaluation.adversarial import AdversarialConfig, run_seeds
from sb3_avt.evaluation.adversarial_curves import (
    AdversarialCurve,
    CurveSummary,
    aggregate,
    curve_grid,
    plot_curves,
)
from sb3_avt.evaluation.report import write_json
from sb3_avt.evaluation.trackers import ResolvedTracker
from sb3_avt.pool.zoo import Zoo

if TYPE_CHECKING:
    from sb3_avt.evaluation.ray_tasks import RaySeedTasks

__all__ = ["PLOT", "REPORT", "RESULTS", "combine", "new_payload", "run_trackers", "write_report"]

RESULTS, PLOT, REPORT = "adversarial.json", "adversarial.png", "README.md"


def _fmt(mean: float | None, sem: float | None = None, digits: int = 1, n: int | None = None) -> str:
    return value_se(mean, f"{{:.{digits}f}}", sem)


def _mean(values: np.ndarray) -> float | None:
    return float(np.mean(values)) if len(values) else None


def write_report(out: Path, payload: dict[str, Any]) -> str:
    """``README.md`` and the plot from the results ``payload``; returns the Markdown."""
    config = payload["config"]
    summaries = {
        name: CurveSummary.from_dict(t["summary"]) for name, t in payload["trackers"].items() if t["curves"]
    }
    if summaries:
        title = f"Adversarial testing (target + {config['num_distractors']} distractors)"
        plot_curves(summaries, title=title).savefig(out / PLOT, dpi=110)
    lines = [
        "# Adversarial testing",
        "",
        f"`{payload['command']}` (git `{payload['git_revision']}`). The tracker is frozen; the target and "
        f"{config['num_distractors']} distractors start from the pool `{payload['zoo']}`'s latest meta "
        f"policies and learn for {config['interactions']:,} interactions in alternating "
        f"{config['phase_interactions']:,}-interaction phases ({' / '.join(config['order'])}), "
        f"seeds {config['seeds']}. Each point of the curve: {config['eval_episodes']} episodes per seed against "
        f"the adversaries as they are then (learning paused), before learning and every "
        f"{config['eval_every']:,} interactions; start: before learning, final: after "
        f"{config['interactions']:,}. Rewards are the tracker's episode returns, mean ± SEM over seeds "
        "(drop: start - final, paired by seed); SR pooled over seeds' episodes; interactions/s: learning "
        "interactions per second of learning (evaluations excluded).",
        "",
        f"![reward curve]({PLOT})",
        "",
        "| tracker | start reward | final reward | drop | start SR | final SR | seeds | interactions/s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, t in payload["trackers"].items():
        if not t["curves"]:
            continue
        row = t["table"]
        lines.append(
            f"| {name} | {_fmt(**row['start'])} | {_fmt(**row['final'])} | {_fmt(**row['drop'])} | "
            f"{_fmt(t['success']['start'], digits=2)} | {_fmt(t['success']['final'], digits=2)} | "
            f"{len(t['curves'])} | {_fmt(t['interactions_per_s'], digits=0)} |"
        )
    lines += ["", "Per seed (mean return of the seed's evaluation episodes):", ""]
    lines += [
        "| tracker | seed | start reward | final reward | start SR | final SR |",
        "|---|---|---|---|---|---|",
    ]
    for name, t in payload["trackers"].items():
        for c in t["curves"]:
            x, y, ok = (np.asarray(c[k]) for k in ("interactions", "returns", "success"))
            first, last = x == 0, x == config["interactions"]
            lines.append(
                f"| {name} | {c['seed']} | {_fmt(_mean(y[first]))} | {_fmt(_mean(y[last]))} | "
                f"{_fmt(_mean(ok[first]), digits=2)} | {_fmt(_mean(ok[last]), digits=2)} |"
            )
    lines += [
        "",
        "Trackers: " + "; ".join(f"{n}: `{t['description']}`" for n, t in payload["trackers"].items()),
    ]
    if payload.get("combined_from"):
        lines += ["", "Combined from the runs (same config and pool):", ""]
        lines += [
            f"- `{r['folder']}`: `{r['command']}` (git `{r['git_revision']}`)"
            for r in payload["combined_from"]
        ]
    text = "\n".join(lines) + "\n"
    write_atomic(out / REPORT, text)
    return text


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
        "observation": tracker.observation,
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
        write_json(self.out / RESULTS, self.payload)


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
        payloads.append(json.loads(path.read_text()))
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
        "format_version": 1,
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
) -> str:
    """Every seed of every tracker, ``payload`` written to ``out`` after each; returns the README.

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
        return write_report(out, payload)
    for label, tracker in trackers.items():
        run_seeds(
            tracker.make,
            zoo,
            config,
            tracker.observation,
            tracker.image_size,
            progress=progress,
            desc=label,
            on_curve=lambda curve, label=label: saver.save(label, curve),
        )
    return write_report(out, payload)
