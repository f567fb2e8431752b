"""The two-stage baselines' suites: evaluate an OpenCV tracker + box controller, replay its failures, report.

A suite is ``nav`` (the simple room's Nav-x settings) or ``transfer`` (the unseen scenes, Urban City
with 4 distractors and Parking Lot with 2); one tracker's results go to ``<out>/<tracker>_<suite>.json``,
rewritten after every setting, and settings already there are kept (a suite can be finished in
several runs). :func:`write_report` makes ``<out>/README.md`` from the files present.
``python -m sb3_avt.evaluate_baselines`` parses the command line and calls these.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sb3_avt.baselines.box_controller import BoxController, load_gains
from sb3_avt.baselines.two_stage import TwoStageTracker
from sb3_avt.common.config_io import git_revision, write_atomic
from sb3_avt.envs.constants import MAX_STEPS
from sb3_avt.evaluation.paper import SIMPLE_ROOM, Figures, PaperTable
from sb3_avt.evaluation.paper import TRANSFER as TRANSFER_TABLE
from sb3_avt.evaluation.report import load_results, markdown_table, save_results
from sb3_avt.evaluation.trackers import DEFAULT_GAINS
from sb3_avt.evaluation.videos import write_failure_videos
from sb3_avt.measure.runner import EvaluationResult, Setting, evaluate

SUITES = ("nav", "transfer")
NAV_SETTINGS = ("nav-0", "nav-1", "nav-2", "nav-3", "nav-4")
#: The unseen scenes of the paper: (scene, setting).
TRANSFER = (("urban", "nav-4"), ("parking", "nav-2"))


def _paper_rows(table: PaperTable, names: tuple[str, ...]) -> dict[str, tuple[Figures, ...]]:
    """The paper's rows of ``names`` in ``table`` (``Ours`` and ``Teacher`` marked as the paper's)."""
    return {
        (f"{n} (paper)" if n in ("Ours", "Teacher") else n): table.rows[n] for n in names if n in table.rows
    }


#: The paper's two-stage rows, its tracker and its teacher (AR / EL / SR), for the tables.
PAPER_NAV = _paper_rows(SIMPLE_ROOM, ("DaSiamRPN", "ATOM", "DiMP", "Ours", "Teacher"))
PAPER_TRANSFER = _paper_rows(TRANSFER_TABLE, ("DaSiamRPN", "ATOM", "DiMP", "Ours"))


@dataclass(frozen=True)
class SuiteRun:
    """One tracker's suite: what to evaluate, where to write, and the failure videos to replay.

    Attributes:
        tracker: ``csrt``, ``kcf`` or ``mil``.
        suite: ``nav`` or ``transfer``.
        settings: the ``nav`` suite's settings (the transfer suite has its own two).
        out: the results folder.
        gains: the tuned gains file (``python -m sb3_avt.baselines.tune``).
        episodes, seed: episode ``i`` uses env seed ``seed + i``.
        max_steps: the episode limit.
        videos: a folder for the first failures' videos (``None``: none).
        videos_per_kind: videos per failure kind and setting.
        progress: show progress bars.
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
    controller, params = load_gains(run.gains, run.tracker)
    path = run.out / f"{run.tracker}_{run.suite}.json"
    results: dict[str, EvaluationResult] = {}
    metadata: dict[str, Any] = {"commands": []}
    if path.exists():
        results, metadata = load_results(path)
    metadata.update(
        {
            "tracker": f"two-stage {run.tracker} + box controller",
            "gains": controller.to_dict(),
            "params": params,
            "git_revision": git_revision(),
        }
    )
    metadata["commands"] = [*metadata.get("commands", []), command]
    timing = metadata.setdefault("timing", {})
    for key, scene, setting in suite_runs(run.suite, run.settings):
        start, cpu = time.perf_counter(), time.process_time()
        tracker = TwoStageTracker(run.tracker, controller, params)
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
    path = run.out / f"{run.tracker}_{run.suite}.json"
    if not path.is_file():
        raise ValueError(f"{path}: no results to replay; evaluate the suite first")
    results, metadata = load_results(path)
    controller = BoxController(**metadata["gains"])
    params = dict(metadata.get("params", {}))
    for key, scene, setting in suite_runs(run.suite, run.settings):
        if key not in results:
            print(f"{key}: not in {path}, skipped")
            continue
        result = results[key]
        env_kwargs = dict(result.config["env_kwargs"])
        result.setting = setting
        _videos(run, TwoStageTracker(run.tracker, controller, params), result, key, scene, env_kwargs)


def _compare_table(
    ours: dict[str, dict[str, Any]],
    paper: dict[str, tuple[Figures, ...]],
    keys: list[str],
    titles: list[str],
) -> list[str]:
    """One row per tracker, ours (measured, 100 episodes) above the paper's, cells AR / EL / SR."""
    lines = ["| tracker | " + " | ".join(titles) + " |", "|" + "---|" * (len(titles) + 1)]
    for name, summaries in ours.items():
        cells = [
            f"{s['AR']:.0f} / {s['EL']:.0f} / {s['SR']:.2f}" if (s := summaries.get(k)) else "not run"
            for k in keys
        ]
        lines.append(f"| {name} (ours) | " + " | ".join(cells) + " |")
    for name, cells in paper.items():
        lines.append(f"| {name} | " + " | ".join(f"{f.AR:g} / {f.EL:g} / {f.SR:.2f}" for f in cells) + " |")
    return lines


def _timing(meta: dict[str, Any]) -> str:
    parts = []
    for key, t in meta.get("timing", {}).items():
        cpu = f", {t['cpu_ms_per_step']} ms CPU" if "cpu_ms_per_step" in t else ""
        parts.append(f"{key} {t['steps']} steps in {t['seconds']} s ({t['ms_per_step']} ms/step wall{cpu})")
    return "Cost: " + "; ".join(parts) + "." if parts else ""


def write_report(out: Path, gains_path: Path) -> str:
    """``<out>/README.md``: gains, each tracker's tables and commands, the paper's figures beside
    ours, the settings not run yet, and ``<out>/notes.md`` (hand-written findings) if present."""
    text = [
        "# Two-stage baselines: OpenCV passive trackers + the bounding-box controller",
        "",
        "Made by `python -m sb3_avt.evaluate_baselines` (this file: `--report`). Each episode the passive "
        "tracker is initialised with the target's true box in the first frame (from the renderer's "
        "segmentation mask), then sees only the 120x120 images; the box controller "
        "(`sb3_avt/baselines/box_controller.py`) maps the box-area error and the horizontal error to "
        "`V_lin = -P_l S_err`, `V_ang = -P_a X_err`, and takes the nearest of the 7 actions. Gains tuned "
        "on Nav-0 only (`python -m sb3_avt.baselines.tune`, seeds 10000+); evaluation episode `i` uses "
        "seed `i`, 100 episodes per row. AR and SR with ± standard errors; mislead / lost split the failures.",
        "",
    ]
    gains = json.loads(gains_path.read_text()) if gains_path.exists() else {}
    if gains:
        text += [
            "## Gains (tuned on Nav-0)",
            "",
            "| tracker | P_l (m/s) | P_a (deg/s) | desired area | desired x | OpenCV params | tuning |",
            "|---|---|---|---|---|---|---|",
        ]
        for name, entry in gains.items():
            g = entry["gains"]
            tuning = (
                f"{len(entry.get('grid', []))} points x {entry.get('episodes_per_point')} episodes, "
                f"max {entry.get('max_steps')} steps, {entry.get('seconds')} s: `{entry.get('command')}`"
            )
            text.append(
                f"| {name} | {g['p_linear']:g} | {g['p_angular']:g} | {g['desired_area']:.4f} | "
                f"{g['desired_x']:.3f} | `{json.dumps(entry.get('params', {}))}` | {tuning} |"
            )
        text.append("")
    trackers = sorted(set(gains) | {p.stem.rsplit("_", 1)[0] for p in out.glob("*_*.json")})
    missing: list[str] = []
    suites = (
        (
            "nav",
            "Simple Room, Nav-0..4",
            list(NAV_SETTINGS),
            [s.replace("nav", "Nav") for s in NAV_SETTINGS],
            PAPER_NAV,
        ),
        (
            "transfer",
            "Unseen scenes",
            [f"{scene}/{setting}" for scene, setting in TRANSFER],
            ["Urban City (4 distractors)", "Parking Lot (2 distractors)"],
            PAPER_TRANSFER,
        ),
    )
    for suite, title, keys, titles, paper in suites:
        ours: dict[str, dict[str, Any]] = {}
        section: list[str] = []
        for name in trackers:
            path = out / f"{name}_{suite}.json"
            results, meta = load_results(path) if path.exists() else ({}, {})
            ours[name] = {k: r.summary for k, r in results.items()}
            todo = [k for k in keys if k not in results]
            if todo:
                settings = " ".join(todo) if suite == "nav" else ""
                missing.append(
                    f"- {name}: {', '.join(todo)}: `python -m sb3_avt.evaluate_baselines --tracker {name} "
                    f"--suite {suite}" + (f" --settings {settings}" if settings else "") + " --episodes 100`"
                )
            if not results:
                continue
            section += [
                f"### {meta.get('tracker', path.stem)} (`{path.name}`)",
                "",
                markdown_table(ours[name]),
                "",
                *(f"- `{c}`" for c in meta.get("commands", [])),
                "",
                _timing(meta),
                "",
            ]
        if not section:
            continue
        text += [
            f"## {title}",
            "",
            *_compare_table(ours, paper, keys, titles),
            "",
            "Cells: AR / EL / SR.",
            "",
        ]
        text += section
    if missing:
        text += ["## Not run yet", "", *missing, ""]
    notes = out / "notes.md"
    if notes.exists():
        text += [notes.read_text().rstrip(), ""]
    readme = "\n".join(text)
    write_atomic(out / "README.md", readme)
    return readme
