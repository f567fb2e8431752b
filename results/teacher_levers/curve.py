"""Tabulate a fine-tuning's learning curve: the eval_<checkpoint>.json files of folders.

    python results/teacher_levers/curve.py runs/lever_motion_4m/curve runs/preset_motion/curve

Each file is ``python -m sb3_avt.evaluate``'s output for one kept checkpoint (``eval_curve.sh``);
the table has one line per checkpoint, in step order within each folder: Nav-0 and Nav-4 AR ± SE,
SR and contact steps an episode.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def rows(folder: Path) -> list[str]:
    lines = []
    for path in sorted(folder.glob("eval_*.json")):
        results = json.loads(path.read_text())["results"]
        cells = [f"`{folder}` {path.stem.removeprefix('eval_')}"]
        for setting in ("nav-0", "nav-4"):
            s = results[setting]["summary"]
            cells += [f"{s['AR']:.1f} ± {s['AR_se']:.1f}", f"{s['SR']:.2f}", f"{s['collisions']:.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def main(folders: list[str]) -> None:
    header = [
        "checkpoint",
        "Nav-0 AR",
        "Nav-0 SR",
        "Nav-0 contacts",
        "Nav-4 AR",
        "Nav-4 SR",
        "Nav-4 contacts",
    ]
    print("| " + " | ".join(header) + " |\n|" + "---|" * len(header))
    for folder in folders:
        print("\n".join(rows(Path(folder))))


if __name__ == "__main__":
    main(sys.argv[1:])
