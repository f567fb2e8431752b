"""Env stepping speed in one process: grounded state, first-person images, and raw rendering.

Usage:
    python benchmarks/bench_env.py [--steps 5000] [--repeats 3] [--image-size 120]

Prints steps per second (median of the repeats) for:
- ``state nav-2``: grounded-state tracker, target and 2 distractors on the navigator;
- ``state all-learned 4d``: every agent acting (random actions), 4 distractors;
- ``image nav-2``: the tracker observing its 120x120 image, 2 scripted distractors;
- ``both nav-2``: image plus grounded state (the teacher-student stage's observation);
- ``render``: ``World.render`` alone (frames per second).
Episode resets are included in the step figures, as in training.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from sb3_avt.common.machine import describe_cpu
from sb3_avt.envs import parallel_env


def _steps_per_second(steps: int, **kwargs) -> float:
    env = parallel_env(**kwargs)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    actions = rng.integers(7, size=(steps, 6))
    start = time.perf_counter()
    for t in range(steps):
        if not env.agents:
            env.reset()
        env.step({a: int(actions[t, k]) for k, a in enumerate(env.agents)})
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed


def _render_fps(frames: int, image_size: int) -> float:
    env = parallel_env(
        num_distractors=2, observation="image", image_size=image_size, scripted=("target", "distractor")
    )
    env.reset(seed=0)
    start = time.perf_counter()
    for k in range(frames):
        if k % 20 == 0:
            env.step({"tracker": 4})  # turn now and then, so the views differ
        env.world.render(env.poses[0])
    elapsed = time.perf_counter() - start
    env.close()
    return frames / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--steps", type=int, default=5000, help="steps per grounded-state measurement")
    parser.add_argument("--image-steps", type=int, default=1500, help="steps per image measurement")
    parser.add_argument("--repeats", type=int, default=3, help="repeats; the median is reported")
    parser.add_argument("--image-size", type=int, default=120)
    args = parser.parse_args()
    print(f"machine: {describe_cpu()}")  # figures compare only on the same processor
    nav = {"scripted": ("target", "distractor")}
    size = args.image_size
    cases = {
        "state nav-2": (args.steps, {"num_distractors": 2, **nav}),
        "state all-learned 4d": (args.steps, {"num_distractors": 4}),
        f"image {size} nav-2": (
            args.image_steps,
            {"num_distractors": 2, "observation": "image", "image_size": size, **nav},
        ),
        f"image {size} nav-2 augmented": (
            args.image_steps,
            {"num_distractors": 2, "observation": "image", "image_size": size, "augment": True, **nav},
        ),
        f"both {size} nav-2": (
            args.image_steps,
            {"num_distractors": 2, "observation": "both", "image_size": size, **nav},
        ),
    }
    print("one process, one thread")
    print(f"{'case':32s} {'steps/s (median)':>18s}   runs")
    for name, (steps, kwargs) in cases.items():
        runs = [_steps_per_second(steps, **kwargs) for _ in range(args.repeats)]
        print(f"{name:32s} {statistics.median(runs):18.0f}   {', '.join(f'{r:.0f}' for r in runs)}")
    runs = [_render_fps(args.image_steps, size) for _ in range(args.repeats)]
    print(
        f"{f'render {size}x{size} (frames/s)':32s} {statistics.median(runs):18.0f}   {', '.join(f'{r:.0f}' for r in runs)}"
    )


if __name__ == "__main__":
    main()
