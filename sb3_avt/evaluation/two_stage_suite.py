"""The two-stage baselines' suites: evaluate a passive tracker + box controller, replay its failures.

A suite is ``nav`` (the simple room's Nav-x settings) or ``transfer`` (the unseen scenes, Urban City
with 4 distractors and Parking Lot with 2); one tracker's results go to ``<out>/<tracker>_<suite>.json``
with the paper's box controller and to ``<out>/<tracker>_follow_<suite>.json`` with the follow
controller (:mod:`sb3_avt.baselines.follow_controller`; the ``oracle`` tracker reads the true box),
rewritten after every setting, and settings already there are kept (a suite can be finished in
several runs); :func:`sb3_avt.reporting.two_stage_readme.write_report` makes ``<out>/README.md`` from
the files present.
``python -m sb3_avt.evaluate_baselines`` parses the command line and calls these.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sb3_avt.baselines.box_controller import BoxController, load_gains
from sb3_avt.baselines.follow_controller import DEFAULT_FOLLOW_GAINS, FollowController, load_follow_controller
from sb3_avt.baselines.two_stage import ORACLE, Controller, TwoStageTracker
from sb3_avt.common.config_io import git_revision
from sb3_avt.envs.constants import MAX_STEPS
from sb3_avt.evaluation.trackers import DEFAULT_GAINS
from sb3_avt.evaluation.videos import write_failure_videos
from sb3_avt.measure.results import load_results, save_results
from sb3_avt.measure.runner import EvaluationResult, Setting, evaluate

SUITES = ("nav", "transfer")
NAV_SETTINGS = ("nav-0", "nav-1", "nav-2", "nav-3", "nav-4")
#: The unseen scenes of the paper: (scene, setting).
TRANSFER = (("urban", "nav-4"), ("parking", "nav-2"))
#: The controllers: the paper's box controller (per-tracker gains) and the follow controller (one for all).
CONTROLLERS = ("box", "follow")


@dataclass(frozen=True)
class SuiteRun:
    """One tracker's suite: what to evaluate, where to write, and the failure videos to replay.

    Attributes:
        tracker: ``csrt``, ``kcf``, ``mil``, ``nanotrack`` or ``oracle`` (the true box, ours only).
        suite: ``nav`` or ``transfer``.
        settings: the ``nav`` suite's settings (the transfer suite has its own two).
        out: the results folder.
        gains: the tuned gains file (``python -m sb3_avt.baselines.tune``).
        episodes, seed: episode ``i`` uses env seed ``seed + i``.
        max_steps: the episode limit.
        videos: a folder for the first failures' videos (``None``: none).
        videos_per_kind: videos per failure kind and setting.
        progress: show progress bars.
        controller: ``box`` (the paper's, gains per tracker from ``gains``) or ``follow`` (from ``follow_gains``).
        follow_gains: the follow controller's gains file (``python -m sb3_avt.baselines.tune_follow``).
        weights: NanoTrack's weights folder (``None``: ``$SB3_AVT_NANOTRACK``, else the shared folder).
    """

    tracker: str
    suite: str = "nav"
    settings: tuple[str, ...] = NAV_SETTINGS
    out: Path = Path("results/baselines")
    gains: Path = DEFAULT_GAINS
    episodes: int = 100
    seed: int = 0
    max_steps: int = MAX_STEPS
    videos: Path | None = None
    videos_per_kind: int = 1
    progress: bool = True
    controller: str = "box"
    follow_gains: Path = DEFAULT_FOLLOW_GAINS
    weights: Path | None = None

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS:
            raise ValueError(f"controller={self.controller!r} unknown; valid: {list(CONTROLLERS)}")

    @property
    def path(self) -> Path:
        """The results file: ``<out>/<tracker>_<suite>.json``, ``<tracker>_follow_<suite>.json`` for ``follow``."""
        middle = "_follow" if self.controller == "follow" else ""
        return self.out / f"{self.tracker}{middle}_{self.suite}.json"

    @property
    def method(self) -> str:
        """The row's method key: the tracker's name (``<tracker>+follow`` for an OpenCV tracker with ``follow``)."""
        if self.controller == "box" or self.tracker in ("nanotrack", ORACLE):
            return self.tracker
        return f"{self.tracker}+follow"

    def load_controller(self) -> tuple[Controller, dict[str, Any]]:
        """The controller and the passive tracker's OpenCV parameters (the follow rows use OpenCV's defaults).

        Raises:
            ValueError: the gains file is missing or lacks the entry.
        """
        if self.controller == "follow":
            return load_follow_controller(self.follow_gains), {}
        return load_gains(self.gains, self.tracker)

    def make_tracker(self, controller: Controller, params: dict[str, Any]) -> TwoStageTracker:
        """A fresh two-stage tracker of this run."""
        return TwoStageTracker(self.tracker, controller, params, self.weights)


def suite_runs(suite: str, settings: list[str]) -> list[tuple[str, str, str]]:
    """``(key, scene, setting)`` of each evaluation of a suite."""
    if suite == "transfer":
        return [(f"{scene}/{setting}", scene, setting) for scene, setting in TRANSFER]
    return [(Setting.parse(s).name, "simple_room", Setting.parse(s).name) for s in settings]


def _order(key: str) -> tuple[int, str]:
    canonical = [*NAV_SETTINGS, *(f"{scene}/{setting}" for scene, setting in TRANSFER)]
    return (canonical.index(key) if key in canonical else len(canonical), key)


def run_suite(run: SuiteRun, command: str) -> dict[str, EvaluationResult]:
    """Evaluate one tracker in one suite, saving the JSON file after every setting."""
    controller, params = run.load_controller()
    path = run.path
    results: dict[str, EvaluationResult] = {}
    metadata: dict[str, Any] = {"commands": []}
    if path.exists():
        results, metadata = load_results(path)
    metadata.update(
        {
            "tracker": f"two-stage {run.tracker} + {run.controller} controller",
            "method": run.method,
            "controller": run.controller,
            "gains": controller.to_dict(),
            "params": params,
            "git_revision": git_revision(),
        }
    )
    metadata["commands"] = [*metadata.get("commands", []), command]
    timing = metadata.setdefault("timing", {})
    for key, scene, setting in suite_runs(run.suite, run.settings):
        start, cpu = time.perf_counter(), time.process_time()
        tracker = run.make_tracker(controller, params)
        env_kwargs = {"scene": scene, "observation": "image", "image_size": 120, "max_steps": run.max_steps}
        result = evaluate(
            tracker,
            setting,
            n_episodes=run.episodes,
            seed=run.seed,
            env_kwargs=env_kwargs,
            progress=run.progress,
        )
        seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
        if run.videos is not None:  # before the result takes the key's name (``urban/nav-4``)
            _videos(run, tracker, result, key, scene, env_kwargs)
        steps = sum(r.length for r in result.records)
        timing[key] = {
            "seconds": round(seconds, 1),
            "steps": steps,
            "ms_per_step": round(1e3 * seconds / steps, 2),  # wall clock, waits for a core included
            "cpu_ms_per_step": round(1e3 * cpu / steps, 2),  # this process's own CPU time
            "cpu_seconds": round(cpu, 1),
        }
        result.setting = key
        results[key] = result
        results = dict(sorted(results.items(), key=lambda item: _order(item[0])))
        save_results(results, path, metadata)
    return results


def _videos(
    run: SuiteRun,
    tracker: TwoStageTracker,
    result: EvaluationResult,
    key: str,
    scene: str,
    env_kwargs: dict[str, Any],
) -> None:
    folder = run.videos / run.tracker / scene
    entries = write_failure_videos(tracker, result, folder, run.videos_per_kind, env_kwargs=env_kwargs)
    print(f"{key}: {len(entries)} failure videos in {folder}")


def replay_videos(run: SuiteRun) -> None:
    """``--videos-only``: failure videos of a suite already evaluated, replaying its stored episodes
    with the gains, parameters and env arguments the file records (nothing is re-evaluated)."""
    path = run.path
    if not path.is_file():
        raise ValueError(f"{path}: no results to replay; evaluate the suite first")
    results, metadata = load_results(path)
    gains = metadata["gains"]
    controller = (
        FollowController(**gains) if metadata.get("controller") == "follow" else BoxController(**gains)
    )
    params = dict(metadata.get("params", {}))
    for key, scene, setting in suite_runs(run.suite, run.settings):
        if key not in results:
            print(f"{key}: not in {path}, skipped")
            continue
        result = results[key]
        env_kwargs = dict(result.config["env_kwargs"])
        result.setting = setting
        _videos(run, run.make_tracker(controller, params), result, key, scene, env_kwargs)
