"""Who walks into whom (issue 14): at every step a pool's meta tracker is in contact with another
player in Nav-4, which player it is and whether each side's commanded velocity points at the other.

    python results/teacher_levers/who_touches.py runs/lever_navgames4_2m/pool 20

Episodes use env seeds 8,000,000 and up (held out: no training, tuning or other measurement here
uses them); actions are sampled (torch seed 0). A contact step is one where the tracker's body touches anything
(the env's ``collided``); it counts as a contact with a player when the nearest player is within
0.8 m (two bodies touch at 0.5 m), else as a wall. "Moving into" means the commanded linear
velocity along the heading the step kept, projected on the line to the other body, is above
0.05 m/s.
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
TOUCH = 0.8  # m: the nearest player this close at a contact step is what the tracker touches
MOVING = 0.05  # m/s towards the other body


def _along(poses: np.ndarray, velocity: np.ndarray, i: int, direction: np.ndarray) -> float:
    """Player ``i``'s commanded speed along ``direction`` (its heading is the one the step kept)."""
    yaw = poses[i, 2]
    return float(velocity[i, 0] * (np.cos(yaw) * direction[0] + np.sin(yaw) * direction[1]))


def main(pool: str, episodes: int) -> None:
    th.set_num_threads(1)
    th.manual_seed(0)  # the sampled actions
    zoo = Zoo.open(pool)
    actor = sb3_tracker(zoo, meta_tracker_entry(zoo))
    # the game gives the tracker what it reads (its motion, for one trained with it)
    view = TrackerView.of(actor.model.observation_space)
    env = parallel_env(num_distractors=4, scripted=("target", "distractor"), **view.env_kwargs())
    steps, walls, who, tracker_in, other_in = 0, 0, [], [], []
    for ep in range(episodes):
        obs, _ = env.reset(seed=SEED + ep)
        actor.reset(["tracker"])
        while env.agents:
            obs, *_ = env.step(actor.act({"tracker": obs["tracker"]}))
            steps += 1
            if not env.collided[0]:
                continue
            p, v = env.poses, env.velocities
            d = np.hypot(p[1:, 0] - p[0, 0], p[1:, 1] - p[0, 1])
            k = 1 + int(np.argmin(d))
            if d[k - 1] > TOUCH:
                walls += 1
                continue
            to_k = (p[k, :2] - p[0, :2]) / max(d[k - 1], 1e-6)
            who.append(k)
            tracker_in.append(_along(p, v, 0, to_k) > MOVING)
            other_in.append(_along(p, v, k, -to_k) > MOVING)
    env.close()
    who, t, o = np.array(who), np.array(tracker_in), np.array(other_in)
    print(
        f"{episodes} Nav-4 episodes, {steps} steps; contact steps: {walls / episodes:.1f} walls and "
        f"{len(who) / episodes:.1f} players an episode"
    )
    print(
        f"of the player contacts: with the target {(who == 1).mean():.2f}, with a distractor {(who > 1).mean():.2f}"
    )
    print(
        f"tracker moving into the player {t.mean():.2f}; the player into the tracker {o.mean():.2f}; "
        f"both {(t & o).mean():.2f}; only the player {(o & ~t).mean():.2f}; only the tracker "
        f"{(t & ~o).mean():.2f}; neither {(~t & ~o).mean():.2f}"
    )


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
