"""How long a pool tracker's contacts last (issue 14): in Nav-4, the runs of consecutive steps in
which the tracker's body touches anything, and the longest run, step by step.

    python results/teacher_levers/contact_runs.py zoo/meta 20 6000000

Episodes use env seeds 8,000,000 and up (held out: no training or tuning uses them), actions sampled
with torch seed 0, the scripted Nav-x walkers driving the target and 4 distractors. A body that
touches another keeps its place for the step (the world's rule), so a walker heading into the
tracker holds it, and the tracker backing into a walker holds them both, until one turns away.
Each line of the trace is (tracker action, tracker in contact, nearest player, its distance, the
target's distance, every player's contact flag).
"""

from __future__ import annotations

import sys

import numpy as np
import torch as th

from sb3_avt.envs import parallel_env
from sb3_avt.envs.observations import TrackerView
from sb3_avt.evaluation.meta import meta_tracker_entry, sb3_tracker
from sb3_avt.pool.zoo import Zoo

SEED = 8_000_000


def main(pool: str, episodes: int, step: int | None) -> None:
    th.set_num_threads(1)
    th.manual_seed(0)  # the sampled actions
    zoo = Zoo.open(pool)
    actor = sb3_tracker(zoo, zoo.get("tracker", step) if step else meta_tracker_entry(zoo))
    # the game gives the tracker what it reads (its motion, for one trained with it)
    view = TrackerView.of(actor.model.observation_space)
    env = parallel_env(num_distractors=4, scripted=("target", "distractor"), **view.env_kwargs())
    runs: list[int] = []
    traces = []
    for ep in range(episodes):
        obs, _ = env.reset(seed=SEED + ep)
        actor.reset(["tracker"])
        run, trace = 0, []
        while env.agents:
            action = actor.act({"tracker": obs["tracker"]})
            obs, *_ = env.step(action)
            p = env.poses
            d = np.hypot(p[1:, 0] - p[0, 0], p[1:, 1] - p[0, 1])
            k = 1 + int(np.argmin(d))
            touching = bool(env.collided[0])
            trace.append(
                (
                    int(action["tracker"]),
                    touching,
                    k,
                    round(float(d[k - 1]), 2),
                    round(float(d[0]), 2),
                    [bool(x) for x in env.collided],
                )
            )
            if touching:
                run += 1
            elif run:
                runs.append(run)
                run = 0
        if run:
            runs.append(run)
        traces.append(trace)
    env.close()
    r = np.array(runs)
    print(f"{episodes} Nav-4 episodes: {r.sum() / episodes:.1f} contact steps an episode in {len(r)} runs")
    print(
        f"run length: mean {r.mean():.1f}, median {np.median(r):.0f}, 90th percentile {np.percentile(r, 90):.0f}, max {r.max()}"
    )
    print(f"share of contact steps in runs of 10 steps or more: {r[r >= 10].sum() / r.sum():.2f}")
    best = (0, 0, 0)
    for e, trace in enumerate(traces):
        run = 0
        for t, row in enumerate(trace):
            run = run + 1 if row[1] else 0
            best = max(best, (run, e, t))
    length, e, t = best
    print(f"longest run: {length} steps, episode {e}, ending at step {t + 1}")
    for row in traces[e][max(0, t - length - 3) : t + 3]:
        print(row)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]) if len(sys.argv) > 3 else None)
