"""The cost of issue 38's free labels: a render with the segmentation, and a DAgger sampler step with labels.

1. render: ``World.render`` of the tracker's view without and with the body-id segmentation (one
   ``getCameraImage`` call either way), then with the label map built and zlib-compressed, in the
   training room (random obstacles, distractors), interleaved, ``--repeats`` rounds;
2. sampler: ``DaggerSampler.step`` of the preset's games (teacher-driven, as in behaviour cloning)
   with ``learner.labels`` off and on, same seed, interleaved, ``--repeats`` rounds of ``--steps``.

Process CPU time (``time.process_time``) per call; one torch thread.

Usage:
    python benchmarks/bench_labels.py [--preset cpu] [--steps 100] [--repeats 3] [--image-size 120]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch as th

from sb3_avt.common.machine import describe_cpu
from sb3_avt.distill.buffer import compress_frame
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.models import make_student_policy, teacher_entry
from sb3_avt.distill.sampler import make_sampler
from sb3_avt.envs.config import EnvConfig
from sb3_avt.envs.tracking_env import TrackingParallelEnv
from sb3_avt.pool.zoo import Zoo


def bench_render(image_size: int, calls: int, repeats: int) -> dict[str, list[float]]:
    env = TrackingParallelEnv(
        EnvConfig(observation="both", num_distractors=3, image_size=image_size, random_obstacles=3)
    )
    env.reset(seed=1)
    env.record_labels = True
    world, pose = env.world, env.poses[0]
    out: dict[str, list[float]] = {"bare": [], "segmentation": [], "labels": []}

    def labelled() -> None:
        env._segmentation = None  # noqa: SLF001 - force the render, as the sampler's next step does
        compress_frame(env.tracker_labels())

    runs = {
        "bare": lambda: world.render(pose),
        "segmentation": lambda: world.render(pose, segmentation=True),
        "labels": labelled,
    }
    for _ in range(repeats):
        for key, fn in runs.items():
            start = time.process_time()
            for _ in range(calls):
                fn()
            out[key].append(1e3 * (time.process_time() - start) / calls)
    env.close()
    return out


def bench_sampler(preset: str, steps: int, repeats: int, overrides: list[str]) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {"without": [], "with": []}
    for _ in range(repeats):
        for key, flag in (("without", "false"), ("with", "true")):
            config = DistillConfig.from_preset(preset, [*overrides, f"learner.labels={flag}"])
            zoo = Zoo.open(config.zoo)
            th.manual_seed(0)
            sampler = make_sampler(config, zoo, teacher_entry(zoo), make_student_policy(config), seed=11)
            sampler.beta_step = 0  # the preset's hold: the teacher drives
            for _ in range(10):
                sampler.step()
            start = time.process_time()
            for _ in range(steps):
                sampler.step()
            out[key].append(1e3 * (time.process_time() - start) / (steps * sampler.env.num_envs))
            sampler.close()
    return out


def _row(name: str, values: list[float], base: list[float]) -> str:
    med, ref = statistics.median(values), statistics.median(base)
    runs = ", ".join(f"{v:.2f}" for v in values)
    return f"| {name} | {med:.2f} ({runs}) | {med / ref:.2f}x |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="cpu")
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--image-size", type=int, default=120)
    args = parser.parse_args()
    th.set_num_threads(1)
    print(f"machine: {describe_cpu()}; numpy {np.__version__}, torch {th.__version__}")
    render = bench_render(args.image_size, args.calls, args.repeats)
    print(f"\n{args.image_size} px render, CPU ms per call (median (runs), against bare)")
    print("| what | ms | ratio |\n|---|---|---|")
    for key in render:
        print(_row(key, render[key], render["bare"]))
    sampler = bench_sampler(args.preset, args.steps, args.repeats, [f"game.image_size={args.image_size}"])
    print(f"\n{args.preset} sampler step, teacher driving, CPU ms per game step")
    print("| labels | ms | ratio |\n|---|---|---|")
    for key in sampler:
        print(_row(key, sampler[key], sampler["without"]))


if __name__ == "__main__":
    main()
