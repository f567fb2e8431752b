"""Self-play games, one local VecEnv against Ray actors, side by side in one run (issue 17).

Both run the tracker learner's games against the pool's target-distractor teams (drawn
``uniform``, batched snapshot bank), the learner's actions random (no network on the learner's
side: the figure is the games' own cost, opponents' inference included). The local VecEnv holds all
``--actors x --games`` games in this process; the Ray backend gives ``--actors`` actors ``--games``
games each. Reported: interactions (game steps) per second of wall clock over ``--seconds`` after
``--warmup`` steps, this process's CPU seconds, and the start-up time (Ray started, actors built).

Usage:
    python benchmarks/bench_ray_selfplay.py --zoo zoo/meta [--actors 2] [--games 4] [--seconds 60]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sb3_avt.common.machine import describe_cpu
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.envs.config import EnvConfig
from sb3_avt.pool.zoo import Zoo
from sb3_avt.selfplay.opponents import PoolOpponents
from sb3_avt.selfplay.ray_vec_env import RaySelfPlayVecEnv
from sb3_avt.selfplay.vec_env import SelfPlayVecEnv


def throughput(env, seconds: float, warmup: int) -> tuple[float, int, float]:
    """Game steps per second over ``seconds`` (and the steps, and this process's CPU seconds)."""
    rng = np.random.default_rng(0)
    env.reset()
    for _ in range(warmup):
        env.step(rng.integers(7, size=env.num_envs))
    steps, began, cpu = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - began < seconds:
        env.step(rng.integers(7, size=env.num_envs))
        steps += env.num_games
    return steps / (time.perf_counter() - began), steps, time.process_time() - cpu


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--zoo", default="zoo/meta")
    p.add_argument("--actors", type=int, default=2)
    p.add_argument("--games", type=int, default=4)
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--warmup", type=int, default=50)
    args = p.parse_args(argv)
    print(f"machine: {describe_cpu()}")  # figures compare only on the same processor
    configure_torch(1)
    game = EnvConfig(num_distractors=(0, 4))
    opponents = PoolOpponents(Zoo.open(args.zoo), "uniform")
    n = args.actors * args.games
    print(f"tracker learner, {n} games, pool teams, {args.seconds:.0f} s after {args.warmup} warm-up steps")
    print("| backend | start-up s | interactions/s | interactions | driver CPU s |\n|---|---|---|---|---|")
    for name, build in (
        (f"local VecEnv ({n} games)", lambda: SelfPlayVecEnv(game, "tracker", opponents, num_games=n)),
        (
            f"Ray ({args.actors} actors x {args.games} games)",
            lambda: RaySelfPlayVecEnv(
                game, "tracker", opponents, num_actors=args.actors, games_per_actor=args.games
            ),
        ),
    ):
        began = time.perf_counter()
        env = build()
        startup = time.perf_counter() - began
        try:
            rate, steps, cpu = throughput(env, args.seconds, args.warmup)
        finally:
            env.close()
        print(f"| {name} | {startup:.1f} | {rate:.1f} | {steps} | {cpu:.1f} |")


if __name__ == "__main__":
    main()
