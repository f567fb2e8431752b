"""Issue 40: per column, how much of the two-stage gap is the tracker and how much the controller.

    python experiments/issue40/gap.py

The gap is ``1 - SR`` of NanoTrack + follow controller. The oracle box (the true box every step)
with the same controller wins ``SR(oracle)``: the rest, ``1 - SR(oracle)``, is the controller's
part; ``SR(oracle) - SR(NanoTrack)`` is the tracker's. Both rows ran on the same seeds, so the
episodes are also split one by one.
"""

from __future__ import annotations

import json
from pathlib import Path

COLUMNS = [
    ("nav", "nav-0"),
    ("nav", "nav-1"),
    ("nav", "nav-2"),
    ("nav", "nav-3"),
    ("nav", "nav-4"),
    ("transfer", "urban/nav-4"),
    ("transfer", "parking/nav-2"),
]
HEADER = (
    "| column | NanoTrack SR | oracle SR | gap: 1 - SR(NanoTrack) | tracker's part | controller's part | "
    "episodes: NanoTrack fails & oracle wins / both fail / NanoTrack wins & oracle fails | "
    "NanoTrack mislead / lost | oracle mislead / lost |\n|---|---|---|---|---|---|---|---|---|"
)


def load(tracker: str, suite: str) -> dict:
    path = Path(f"results/baselines/{tracker}_follow_{suite}.json")
    return json.loads(path.read_text())["results"] if path.exists() else {}


def row(key: str, nano: dict, oracle: dict) -> str:
    n, o = nano["summary"], oracle["summary"]
    by_seed = {r["seed"]: r["success"] for r in nano["records"]}
    oracle_by_seed = {r["seed"]: r["success"] for r in oracle["records"]}
    if set(by_seed) != set(oracle_by_seed):
        raise ValueError(f"{key}: the two rows ran different seeds")
    tracker = sum(not by_seed[s] and oracle_by_seed[s] for s in by_seed)
    both = sum(not by_seed[s] and not oracle_by_seed[s] for s in by_seed)
    reverse = sum(by_seed[s] and not oracle_by_seed[s] for s in by_seed)
    return (
        f"| {key} | {n['SR']:.2f} ± {n['SR_se']:.2f} | {o['SR']:.2f} ± {o['SR_se']:.2f} | {1 - n['SR']:.2f} | "
        f"{o['SR'] - n['SR']:+.2f} | {1 - o['SR']:.2f} | {tracker} / {both} / {reverse} | "
        f"{n['mislead']:.2f} / {n['lost']:.2f} | {o['mislead']:.2f} / {o['lost']:.2f} |"
    )


def main() -> None:
    print(HEADER)
    for suite, key in COLUMNS:
        nano, oracle = load("nanotrack", suite).get(key), load("oracle", suite).get(key)
        if nano is None or oracle is None:
            print(
                f"| {key} | {'not run' if nano is None else nano['summary']['SR']} | "
                f"{'not run' if oracle is None else oracle['summary']['SR']} | | | | | | |"
            )
        else:
            print(row(key, nano, oracle))


if __name__ == "__main__":
    main()
