"""Add one lever's rows to results/teacher_levers/levers.json (atomically) and rewrite its table.

    python results/teacher_levers/summarise_levers.py NAME RUN_DIR "OVERRIDES"

Reads RUN_DIR/eval_<rule>.json (written by ``python -m sb3_avt.evaluate``) for both collision rules
and the fine-tuning's time file, and keeps, per lever: the overrides, the tracker file, the commands,
the wall and CPU seconds of the fine-tuning, and AR / SR / EL / mislead / lost / collisions (steps in
contact with a wall, an obstacle or a player, an episode's mean) per setting and rule.
RUN_DIR/eval_obstacles.json, where ``obstacle_eval.sh`` wrote it (the room with 4 random
obstacles, contact rule), is kept as the rule ``"contact, 4 random obstacles"``, and
RUN_DIR/cone/meta_tracker.json (``evaluate_meta --visibility cone``: Nav-0..4 and Meta-2 under the
SPEC's rule) as ``"cone"``; a lever already in the file keeps its other rows. The cone tables live
here and not as results files of their own, so that ``python -m sb3_avt.report`` never reads a
candidate as the shipped teacher.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

HERE = Path(__file__).parent
OUT = HERE / "levers.json"


def _time(path: Path) -> dict[str, float]:
    text = path.read_text()
    user = float(re.search(r"User time \(seconds\): ([\d.]+)", text).group(1))
    system = float(re.search(r"System time \(seconds\): ([\d.]+)", text).group(1))
    h, m, s = ([0] + [float(x) for x in re.search(r"Elapsed .*: ([\d:.]+)", text).group(1).split(":")])[-3:]
    return {"wall_s": h * 3600 + m * 60 + s, "cpu_s": user + system}


def add_cone(lever: dict, table: dict) -> None:
    """``evaluate_meta``'s cone-rule table (``meta_tracker.json``) as the lever's rule ``"cone"``."""
    keys = ("AR", "AR_se", "SR", "SR_se", "EL", "mislead", "lost", "Freq")
    lever["rules"]["cone"] = {
        "command": table["command"],
        "tracker": table["tracker"],
        "settings": {k: {x: row.get(x) for x in keys} for k, row in table["rows"].items()},
    }


def main(name: str, run: str, overrides: str) -> None:
    levers = json.loads(OUT.read_text()) if OUT.exists() else {}
    timing = HERE / f"{name}.time"  # none for the shipped meta tracker: it is not fine-tuned here
    lever: dict = levers.get(name) or {
        "overrides": overrides.split(),
        "fine_tuning": _time(timing) if timing.exists() else None,
        "rules": {},
    }
    if overrides:
        lever["overrides"] = overrides.split()
    files = {"contact": "eval_contact.json", "players": "eval_players.json"}
    files["contact, 4 random obstacles"] = "eval_obstacles.json"
    for rule, file in files.items():
        if not (Path(run) / file).exists():
            continue
        data = json.loads((Path(run) / file).read_text())
        meta = data["metadata"]
        lever["tracker"] = meta["tracker"]
        lever["rules"][rule] = {
            "command": meta["command"],
            "git_revision": meta["git_revision"],
            "settings": {
                k: {
                    x: v["summary"].get(x)
                    for x in ("AR", "AR_se", "SR", "SR_se", "EL", "mislead", "lost", "collisions")
                }
                for k, v in data["results"].items()
            },
        }
    cone = Path(run) / "cone" / "meta_tracker.json"
    if cone.exists():
        add_cone(lever, json.loads(cone.read_text()))
    levers[name] = lever
    tmp = OUT.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(levers, indent=2) + "\n")
    tmp.replace(OUT)
    print(f"{OUT}: lever {name} written")


if __name__ == "__main__":
    main(*sys.argv[1:4])
