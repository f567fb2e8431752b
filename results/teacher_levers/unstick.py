"""What the step-4M meta tracker loses to staying stuck (issue 14): Nav-4 with and without a
privileged override that, on the step after the tracker was blocked next to a player (nearer than
0.6 m), drives away from it (forward when it is behind, backward when in front).

    python results/teacher_levers/unstick.py on 50 4000000
    python results/teacher_levers/unstick.py off 50 4000000

A diagnostic, not a tracker: the override reads the env's contact flags and poses. Episodes use env
seeds 9,000,000 and up (no training, tuning or table uses them), actions sampled with torch seed 0.
"""

from __future__ import annotations

import sys

import numpy as np
import torch as th

from sb3_avt.envs import parallel_env
from sb3_avt.envs.observations import TrackerView
from sb3_avt.evaluation.meta import sb3_tracker
from sb3_avt.pool.zoo import Zoo

SEED = 9_000_000


def main(override: bool, episodes: int, step: int) -> None:
    th.set_num_threads(1)
    th.manual_seed(0)
    zoo = Zoo.open("zoo/meta")
    actor = sb3_tracker(zoo, zoo.get("tracker", step))
    # the game gives the tracker what it reads (its motion, for one trained with it)
    view = TrackerView.of(actor.model.observation_space)
    env = parallel_env(num_distractors=4, scripted=("target", "distractor"), **view.env_kwargs())
    returns, contacts, wins = [], [], []
    for ep in range(episodes):
        obs, _ = env.reset(seed=SEED + ep)
        actor.reset(["tracker"])
        total, touched, blocked = 0.0, 0, False
        while env.agents:
            action = actor.act({"tracker": obs["tracker"]})
            if override and blocked:
                p, n = env.poses, env.num_players
                d = np.hypot(p[1:n, 0] - p[0, 0], p[1:n, 1] - p[0, 1])
                k = 1 + int(np.argmin(d))
                if d[k - 1] < 0.6:
                    bearing = np.arctan2(p[k, 1] - p[0, 1], p[k, 0] - p[0, 0]) - p[0, 2]
                    bearing = (bearing + np.pi) % (2 * np.pi) - np.pi
                    action = {"tracker": 0 if abs(bearing) > np.pi / 2 else 1}
            obs, rewards, terminations, _, _ = env.step(action)
            total += rewards["tracker"]
            blocked = bool(env.collided[0])
            touched += blocked
            if not env.agents:
                wins.append(not any(terminations.values()))
        returns.append(total)
        contacts.append(touched)
    env.close()
    r = np.array(returns)
    print(
        f"override {'on' if override else 'off'}, {episodes} Nav-4 episodes: AR {r.mean():.1f} "
        f"± {r.std(ddof=1) / np.sqrt(episodes):.1f}, contact steps {np.mean(contacts):.1f}, SR {np.mean(wins):.2f}"
    )


if __name__ == "__main__":
    main(sys.argv[1] == "on", int(sys.argv[2]), int(sys.argv[3]))
