"""Issue 40: the student's "above every two-stage baseline" claim, column by column, with standard errors.

    python experiments/issue40/claim.py results/student ours_cpu_preset_52k_of_2m_dagger_steps_2_609_updates

Compares a student's rows (``<folder>/<stem>_<scene>.json``, seeds 9,000,000+) with NanoTrack +
follow controller (same seeds) and the best OpenCV row (seeds 0..99). "above" / "below": the SR
difference is more than two standard errors (``sqrt(se1^2 + se2^2)``) from zero; else "level". An
SR of 0 or 1 has a standard error of 0, so a difference against it rests on the other row's alone.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

COLUMNS = [
    ("simple_room", "Nav-0", "nav-0"),
    ("simple_room", "Nav-1", "nav-1"),
    ("simple_room", "Nav-2", "nav-2"),
    ("simple_room", "Nav-3", "nav-3"),
    ("simple_room", "Nav-4", "nav-4"),
    ("urban", "Nav-4", "urban/nav-4"),
    ("parking", "Nav-2", "parking/nav-2"),
]


def two_stage(name: str, key: str) -> dict | None:
    path = Path(f"results/baselines/{name}_{'transfer' if '/' in key else 'nav'}.json")
    result = json.loads(path.read_text())["results"].get(key) if path.exists() else None
    return result and result["summary"]


def cell(summary: dict, key: str) -> str:
    digits = 2 if key == "SR" else 0
    return f"{summary[key]:.{digits}f} ± {summary[key + '_se']:.{digits}f}"


def verdict(diff: float, se: float) -> str:
    z = diff / se if se > 0 else math.copysign(math.inf, diff) if diff else 0.0
    return "above" if z > 2 else "below" if z < -2 else "level (within 2 SE)"


def main(folder: str, stem: str) -> None:
    print(
        "| column | student SR | student AR | NanoTrack + follow SR | its AR | SR: student - NanoTrack | "
        "AR: student - NanoTrack | student vs NanoTrack (SR) | best OpenCV SR |\n|---|---|---|---|---|---|---|---|---|"
    )
    for scene, column, key in COLUMNS:
        student = json.loads(Path(f"{folder}/{stem}_{scene}.json").read_text())["rows"][column]
        nano = two_stage("nanotrack_follow", key)
        best = max((two_stage(t, key) or {"SR": math.nan})["SR"] for t in ("csrt", "kcf", "mil"))
        head = f"| {scene} {column} | {cell(student, 'SR')} | {cell(student, 'AR')} |"
        if nano is None:
            print(f"{head} not run | | | | | {best:.2f} |")
            continue
        dsr, se = student["SR"] - nano["SR"], math.hypot(student["SR_se"], nano["SR_se"])
        dar, se_ar = student["AR"] - nano["AR"], math.hypot(student["AR_se"], nano["AR_se"])
        print(
            f"{head} {cell(nano, 'SR')} | {cell(nano, 'AR')} | {dsr:+.2f} ± {se:.2f} | {dar:+.0f} ± {se_ar:.0f} | "
            f"{verdict(dsr, se)} | {best:.2f} |"
        )


if __name__ == "__main__":
    main(*sys.argv[1:3])
