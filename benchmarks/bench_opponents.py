"""Frozen pool opponents: one SB3 call per snapshot against the grouped ``SnapshotBank`` pass.

    python benchmarks/bench_opponents.py --zoo zoo/meta --repeats 2

The fine-tuning set-up: the pool's last self-play tracker learns (``FastRecurrentPPO`` through the
pool's loader, lr 5e-4) in 8 games whose target-distractor teams are drawn uniformly from the whole
pool every episode; both variants run back to back in one process, ``repeats`` rounds.
"""

from __future__ import annotations

import argparse
import time

import torch as th

from sb3_avt.envs.config import EnvConfig
from sb3_avt.selfplay.normalize import ReturnNormalizer
from sb3_avt.selfplay.opponents import PoolOpponents
from sb3_avt.selfplay.vec_env import SelfPlayVecEnv
from sb3_avt.selfplay.zoo import Zoo


def measure(zoo: Zoo, batched: bool, timesteps: int, games: int, seed: int) -> float:
    """Interactions per second of tracker learning against pool teams."""
    entry = max(
        (e for e in zoo.entries("tracker") if not e.metrics.get("meta_tracker")), key=lambda e: e.step
    )
    env = SelfPlayVecEnv(
        EnvConfig(num_distractors=(0, 4)),
        "tracker",
        PoolOpponents(zoo, "uniform", batched=batched),
        num_games=games,
        seed=seed,
        normalizer=ReturnNormalizer(gamma=0.95),
    )
    try:
        model = zoo.load(entry, env=env, learning_rate=5e-4)
        model.tensorboard_log = None
        model.learn(1024)  # warm-up: snapshots loaded, first rollout
        start = time.perf_counter()
        model.learn(timesteps, reset_num_timesteps=False)
        return timesteps / (time.perf_counter() - start)
    finally:
        env.close()


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--zoo", default="zoo/meta")
    parser.add_argument("--timesteps", type=int, default=4096)
    parser.add_argument("--games", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    th.set_num_threads(1)
    zoo = Zoo.open(args.zoo)
    rates: dict[bool, list[float]] = {False: [], True: []}
    for _ in range(args.repeats):
        for batched in (False, True):
            rates[batched].append(measure(zoo, batched, args.timesteps, args.games, seed=1))
    print(f"pool {args.zoo}: {len(zoo.entries('target'))} target snapshots, {args.games} games\n")
    print("| opponents | interactions/s |\n|---|---|")
    for batched, label in ((False, "one SB3 call per snapshot"), (True, "SnapshotBank (grouped pass)")):
        print(f"| {label} | {' / '.join(f'{r:.0f}' for r in rates[batched])} |")


if __name__ == "__main__":
    main()
