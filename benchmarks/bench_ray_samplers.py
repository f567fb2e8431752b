"""DAgger samplers, local processes against Ray actors, side by side in one run (issue 17).

Both backends run the same samplers (``--samplers`` of them, ``--games`` games each, the student
acting: beta 0, so every step has the student's and the teacher's forward passes) on the `cpu`
preset's games, with no learner: the figure is the samplers' own throughput, collected steps per
second of wall clock, measured over ``--seconds`` after a warm-up episode per sampler, and the
start-up time of each backend (processes spawned, or Ray started and its actors built). The
difference is what the object store and ``ray.wait`` cost against queues.

Usage:
    python benchmarks/bench_ray_samplers.py --zoo zoo/meta [--samplers 2] [--games 2] [--seconds 60]
"""

from __future__ import annotations

import argparse
import time

from sb3_avt.common.machine import describe_cpu
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.models import make_student, state_dict_to_numpy, teacher_entry
from sb3_avt.distill.ray_workers import RaySamplers
from sb3_avt.distill.workers import SamplerProcesses
from sb3_avt.pool.zoo import Zoo


def throughput(source, seconds: float, n: int) -> tuple[float, int, int]:
    """Steps per second over ``seconds`` after every sampler delivered one episode."""
    seen: set[int] = set()
    while len(seen) < n:  # warm-up: an episode from each sampler
        seen.update(int(e.info["sampler"]) for e in source.get(timeout=5.0))
    steps = episodes = 0
    began = time.perf_counter()
    while time.perf_counter() - began < seconds:
        for e in source.get(timeout=1.0):
            steps += e.length
            episodes += 1
    return steps / (time.perf_counter() - began), steps, episodes


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--zoo", default="zoo/meta")
    p.add_argument("--samplers", type=int, default=2)
    p.add_argument("--games", type=int, default=2)
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--max-steps", type=int, default=100, help="episode length (short, so episodes flow)")
    args = p.parse_args(argv)
    print(f"machine: {describe_cpu()}")  # figures compare only on the same processor
    sets = [
        f"zoo={args.zoo}",
        f"sampler.num_samplers={args.samplers}",
        f"sampler.games_per_sampler={args.games}",
        "sampler.navigator_games=0",
        "sampler.beta={kind: constant, start: 0.0}",
        f"game.max_steps={args.max_steps}",
        "curriculum=[]",
    ]
    config = DistillConfig.from_preset("cpu", sets)
    zoo = Zoo.open(config.zoo)
    teacher = teacher_entry(zoo, config.teacher_step)
    params = state_dict_to_numpy(make_student(config, "cpu", seed=0).policy)
    print(f"{args.samplers} samplers x {args.games} games, student acting, {args.max_steps}-step episodes")
    print("| backend | start-up s | steps/s | steps | episodes |\n|---|---|---|---|---|")
    for name, build in (
        ("local processes", lambda: SamplerProcesses(config, teacher.step, params, 0, seed=0)),
        ("Ray actors", lambda: RaySamplers(config, teacher.step, params, 0, seed=0)),
    ):
        began = time.perf_counter()
        source = build()
        rate, steps, episodes = throughput(source, args.seconds, args.samplers)
        startup = time.perf_counter() - began - args.seconds
        source.close()
        print(f"| {name} | {startup:.1f} (incl. warm-up) | {rate:.1f} | {steps} | {episodes} |")


if __name__ == "__main__":
    main()
