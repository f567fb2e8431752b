"""How closely a pool's meta tracker follows (issue 14): per step of Nav-x episodes, the target's
distance, the distance term of the reward (1 - d) and the contacts, for each tracker given.

    python results/teacher_levers/standoff.py nav-0 20 zoo/meta:2500000 zoo/meta:4000000

``POOL:STEP`` picks a tracker entry by step (``POOL`` alone: the pool's meta tracker). Episodes use
env seeds 8,000,000 and up (held out), actions sampled with torch seed 0; the scripted Nav-x walkers
drive the target and distractors. The reward the env pays each step is ``1 - d`` minus 1 for a step
in contact with anything, so the two columns add up to the episode's return.
"""

from __future__ import annotations

import sys

import numpy as np
import torch as th

from sb3_avt.envs import parallel_env
from sb3_avt.envs.observations import TrackerView
from sb3_avt.evaluation.meta import meta_tracker_entry, sb3_tracker
from sb3_avt.measure.runner import Setting
from sb3_avt.pool.zoo import Zoo

SEED = 8_000_000


def measure(spec: str, setting: str, episodes: int) -> str:
    pool, _, step = spec.partition(":")
    zoo = Zoo.open(pool)
    entry = zoo.get("tracker", int(step)) if step else meta_tracker_entry(zoo)
    th.manual_seed(0)
    actor = sb3_tracker(zoo, entry)
    n = Setting.parse(setting).num_distractors
    # the game gives the tracker what it reads (its motion, for one trained with it)
    view = TrackerView.of(actor.model.observation_space)
    env = parallel_env(num_distractors=n, scripted=("target", "distractor"), **view.env_kwargs())
    rho, distance_term, contacts, returns = [], [], 0, []
    for ep in range(episodes):
        obs, _ = env.reset(seed=SEED + ep)
        actor.reset(["tracker"])
        total = 0.0
        while env.agents:
            obs, rewards, *_ = env.step(actor.act({"tracker": obs["tracker"]}))
            rho.append(env.distances[1])
            distance_term.append(1.0 - env.tracking_errors[1])
            contacts += int(env.collided[0])
            total += rewards["tracker"]
        returns.append(total)
    env.close()
    rho = np.array(rho)
    return (
        f"| {spec} (step {entry.step:,}) | {np.median(rho):.2f} | {(rho > 2.5).mean():.2f} | "
        f"{np.sum(distance_term) / episodes:.1f} | {contacts / episodes:.1f} | {np.mean(returns):.1f} |"
    )


def main(setting: str, episodes: int, specs: list[str]) -> None:
    th.set_num_threads(1)
    print(f"{setting}, {episodes} episodes (seeds {SEED:,} and up)\n")
    print(
        "| tracker | median distance (m) | steps beyond 2.5 m | distance term an episode | contact steps an episode | return |"
    )
    print("|---|---|---|---|---|---|")
    for spec in specs:
        print(measure(spec, setting, episodes))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3:])
