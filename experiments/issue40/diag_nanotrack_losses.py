"""Issue 40: where NanoTrack loses the target in the Nav-0 episodes that the oracle box wins.

    python experiments/issue40/diag_nanotrack_losses.py [--episodes 4]

Replays those episodes (same seeds, same controller) and prints, at the first step where
NanoTrack's box overlaps the true box by IoU < 0.1: the step, NanoTrack's score, the target's
distance and whether it was in view; and the median score before.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

from sb3_avt.baselines.follow_controller import load_follow_controller
from sb3_avt.baselines.two_stage import TwoStageTracker
from sb3_avt.measure.runner import replay_episode


def iou(a, b) -> float:
    if a is None or b is None:
        return 0.0
    ax, ay, aw, ah = a
    bx, by, bw, bh = b
    w = max(0.0, min(ax + aw, bx + bw) - max(ax, bx))
    h = max(0.0, min(ay + ah, by + bh) - max(ay, by))
    return w * h / (aw * ah + bw * bh - w * h)


def records(tracker: str) -> dict[int, bool]:
    data = json.loads(Path(f"results/baselines/{tracker}_follow_nav.json").read_text())
    return {r["seed"]: r["success"] for r in data["results"]["nav-0"]["records"]}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--episodes", type=int, default=4)
    args = p.parse_args()
    cv2.setNumThreads(1)
    nano, oracle = records("nanotrack"), records("oracle")
    seeds = [s for s in nano if not nano[s] and oracle[s]][: args.episodes]
    controller = load_follow_controller()
    env_kwargs = {"observation": "image", "image_size": 120, "max_steps": 500}
    for seed in seeds:
        tracker = TwoStageTracker("nanotrack", controller)
        rows: list[tuple] = []

        def on_step(env, tracker=tracker, rows=rows) -> None:
            rows.append(
                (iou(tracker.box, env.target_box()), tracker.score, float(env._rho[1]), bool(env.visible[1]))
            )

        record = replay_episode(tracker, "nav-0", seed=seed, env_kwargs=env_kwargs, on_step=on_step)
        rows = rows[1:]  # the first call comes before the first act
        bad = [i for i, r in enumerate(rows) if r[0] < 0.1]
        if not bad:
            print(f"seed {seed}: {record.failure} at step {record.length}, box never off the target")
            continue
        i = bad[0]
        before = np.median([r[1] for r in rows[1:i] if r[1] is not None]) if i > 1 else float("nan")
        print(
            f"seed {seed}: {record.failure} at step {record.length}; IoU < 0.1 first at step {i}: score "
            f"{rows[i][1]:.3f}, target {rows[i][2]:.2f} m away, in view {rows[i][3]}; median score before {before:.3f}"
        )


if __name__ == "__main__":
    main()
