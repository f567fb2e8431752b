"""The two-stage baselines' report: ``<out>/README.md`` from the suites' results files present.

The files are those :func:`sb3_avt.evaluation.two_stage_suite.run_suite` writes,
``<out>/<tracker>_<suite>.json`` (the paper's box controller) and ``<out>/<tracker>_follow_<suite>.json``
(the follow controller, issue 40: NanoTrack, and the oracle box labelled as privileged); the paper's
two-stage rows are put beside ours.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from sb3_avt.baselines.follow_controller import DEFAULT_FOLLOW_GAINS, FOLLOW
from sb3_avt.baselines.two_stage import ORACLE
from sb3_avt.common.config_io import write_atomic
from sb3_avt.evaluation.paper import SIMPLE_ROOM, Figures, PaperTable
from sb3_avt.evaluation.paper import TRANSFER as TRANSFER_TABLE
from sb3_avt.evaluation.two_stage_suite import NAV_SETTINGS, TRANSFER
from sb3_avt.measure.results import GainsFile, load_results
from sb3_avt.reporting.tables import markdown_table, summary_markdown

__all__ = ["PAPER_NAV", "PAPER_TRANSFER", "write_report"]


def _paper_rows(table: PaperTable, names: tuple[str, ...]) -> dict[str, tuple[Figures, ...]]:
    """The paper's rows of ``names`` in ``table`` (``Ours`` and ``Teacher`` marked as the paper's)."""
    return {
        (f"{n} (paper)" if n in ("Ours", "Teacher") else n): table.rows[n] for n in names if n in table.rows
    }


#: The paper's two-stage rows, its tracker and its teacher (AR / EL / SR), for the tables.
PAPER_NAV = _paper_rows(SIMPLE_ROOM, ("DaSiamRPN", "ATOM", "DiMP", "Ours", "Teacher"))
PAPER_TRANSFER = _paper_rows(TRANSFER_TABLE, ("DaSiamRPN", "ATOM", "DiMP", "Ours"))


def _compare_table(
    ours: dict[str, dict[str, Any]],
    paper: dict[str, tuple[Figures, ...]],
    keys: list[str],
    titles: list[str],
) -> list[str]:
    """One row per tracker, ours (measured, 100 episodes) above the paper's, cells AR / EL / SR."""
    rows = [
        [
            _label(name),
            *(
                f"{s['AR']:.0f} / {s['EL']:.0f} / {s['SR']:.2f}" if (s := summaries.get(k)) else "not run"
                for k in keys
            ),
        ]
        for name, summaries in ours.items()
    ]
    rows += [[name, *(f"{f.AR:g} / {f.EL:g} / {f.SR:.2f}" for f in cells)] for name, cells in paper.items()]
    return markdown_table(["tracker", *titles], rows).split("\n")


def _label(name: str) -> str:
    """A results name (``csrt``, ``nanotrack_follow``, ``oracle_follow``) as a table row's label."""
    tracker, _, controller = name.partition("_")
    if tracker == ORACLE:
        return "oracle box + follow (ours; privileged: the true box, not a baseline)"
    return f"{tracker} + follow (ours)" if controller else f"{tracker} (ours)"


def _command(name: str) -> str:
    tracker, _, controller = name.partition("_")
    return f"--tracker {tracker}" + (f" --controller {controller} --seed 9000000" if controller else "")


def _follow_gains(path: Path) -> list[str]:
    """The follow controller's section: its gains, set-point and tuning grid (empty without the file)."""
    entry = GainsFile.read(path).trackers.get(FOLLOW) if path.exists() else None
    if entry is None:
        return []
    g = entry["gains"]
    grid = [
        [
            f"{r['p_distance']:g}",
            f"{r['p_angular']:g}",
            f"{r['lost_score']:g}",
            f"{r['AR']:.1f}",
            f"{r['EL']:.0f}",
            f"{r['SR']:.2f}",
        ]
        for r in entry.get("grid", [])
    ]
    return [
        "## Follow controller (issue 40; one for NanoTrack and the oracle)",
        "",
        f"`V_lin = P_d (rho - 2.5)` with `rho = 2.5 m * h* / h` read from the box height, `V_ang = -P_a X_err`, "
        f"nearest of the 7 actions (`sb3_avt/baselines/follow_controller.py`). Tuned: P_d = {g['p_distance']:g} "
        f"m/s per m, P_a = {g['p_angular']:g} deg/s, lost_score = {g['lost_score']:g}; set-point h* = "
        f"{g['desired_height']:.4f} of the image height, x* = {g['desired_x']:.3f}. {entry.get('tuned_on')}, "
        f"{entry.get('episodes_per_point')} episodes x max {entry.get('max_steps')} steps a point, seeds "
        f"{entry.get('seeds')}, {entry.get('seconds')} s wall / {entry.get('cpu_seconds')} s CPU: "
        f"`{entry.get('command')}`",
        "",
        markdown_table(["P_d", "P_a", "lost_score", "AR", "EL", "SR"], grid),
        "",
        *(_earlier_grid(e) for e in entry.get("earlier_grids", [])),
        "",
    ]


def _earlier_grid(entry: dict[str, Any]) -> str:
    """One line of a grid tuned before the stored one (the file keeps it under ``earlier_grids``)."""
    rows = entry.get("grid") or []
    best = max(rows, key=lambda r: (r["AR"], r["SR"])) if rows else None
    found = (
        f"best P_d {best['p_distance']:g}, P_a {best['p_angular']:g}, lost_score {best['lost_score']:g} "
        f"(AR {best['AR']:.1f}, SR {best['SR']:.2f})"
        if best
        else "empty"
    )
    return (
        f"- Earlier grid, {len(rows)} points, seeds {entry.get('seeds')}, {entry.get('seconds')} s wall / "
        f"{entry.get('cpu_seconds')} s CPU: {found}: `{entry.get('command')}`"
    )


def _timing(meta: dict[str, Any]) -> str:
    parts = []
    for key, t in meta.get("timing", {}).items():
        cpu = f", {t['cpu_ms_per_step']} ms CPU" if "cpu_ms_per_step" in t else ""
        parts.append(f"{key} {t['steps']} steps in {t['seconds']} s ({t['ms_per_step']} ms/step wall{cpu})")
    return "Cost: " + "; ".join(parts) + "." if parts else ""


def write_report(out: Path, gains_path: Path, follow_gains: Path = DEFAULT_FOLLOW_GAINS) -> str:
    """``<out>/README.md``: gains, each tracker's tables and commands, the paper's figures beside
    ours, the settings not run yet, and ``<out>/notes.md`` (hand-written findings) if present."""
    text = [
        "# Two-stage baselines: passive trackers + a box controller",
        "",
        "Made by `python -m sb3_avt.evaluate_baselines` (this file: `--report`). Each episode the passive "
        "tracker is initialised with the target's true box in the first frame (from the renderer's "
        "segmentation mask), then sees only the 120x120 images; the box controller "
        "(`sb3_avt/baselines/box_controller.py`) maps the box-area error and the horizontal error to "
        "`V_lin = -P_l S_err`, `V_ang = -P_a X_err`, and takes the nearest of the 7 actions. Gains tuned "
        "on Nav-0 only (`python -m sb3_avt.baselines.tune`, seeds 10000+); evaluation episode `i` uses "
        "seed `i`, 100 episodes per row. AR and SR with ± standard errors; mislead / lost split the failures.",
        "",
        "The `+ follow` rows (issue 40) are NanoTrack v2 (a deep Siamese tracker, `sb3_avt/baselines/nanotrack.py`; "
        "its ONNX weights are read from a folder, never shipped) and the oracle (the true box from the segmentation "
        "every step: privileged, it shows what the controller alone can do) with the follow controller below, "
        "on the held-out seeds 9,000,000 + `i` of the student's rows (so those rows are paired with the student's), "
        "100 episodes per row.",
        "",
    ]
    gains = GainsFile.read(gains_path).trackers if gains_path.exists() else {}
    if gains:
        rows = []
        for name, entry in gains.items():
            g = entry["gains"]
            tuning = (
                f"{len(entry.get('grid', []))} points x {entry.get('episodes_per_point')} episodes, "
                f"max {entry.get('max_steps')} steps, {entry.get('seconds')} s: `{entry.get('command')}`"
            )
            rows.append(
                [
                    name,
                    f"{g['p_linear']:g}",
                    f"{g['p_angular']:g}",
                    f"{g['desired_area']:.4f}",
                    f"{g['desired_x']:.3f}",
                    f"`{json.dumps(entry.get('params', {}))}`",
                    tuning,
                ]
            )
        header = [
            "tracker",
            "P_l (m/s)",
            "P_a (deg/s)",
            "desired area",
            "desired x",
            "OpenCV params",
            "tuning",
        ]
        text += ["## Gains (tuned on Nav-0)", "", markdown_table(header, rows), ""]
    text += _follow_gains(follow_gains)
    suffixes = ("_nav", "_transfer")
    found = {p.stem.rsplit("_", 1)[0] for p in out.glob("*.json") if p.stem.endswith(suffixes)}
    trackers = sorted(set(gains) | found)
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
                    f"- {name}: {', '.join(todo)}: `python -m sb3_avt.evaluate_baselines {_command(name)} "
                    f"--suite {suite}" + (f" --settings {settings}" if settings else "") + " --episodes 100`"
                )
            if not results:
                continue
            section += [
                f"### {meta.get('tracker', path.stem)} (`{path.name}`)",
                "",
                summary_markdown(ours[name]),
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
