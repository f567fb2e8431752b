"""Per-step CPU cost of the two-stage trackers: the env step beside the tracker's ``act``.

Usage:
    python benchmarks/bench_two_stage.py [--steps 300] [--trackers kcf csrt nanotrack oracle]

For each tracker and setting (Nav-0, Nav-4; 120x120 images, scripted players), runs ``--steps``
steps (episode resets included, each episode's tracker initialised on the true first box as in
evaluation) and prints this process's CPU milliseconds per step (``time.process_time``, robust to
a shared machine) in ``env.step`` and in the tracker's ``act``. OpenCV and torch run one thread.
The box trackers use ``results/baselines/gains.json``, NanoTrack and the oracle the follow
controller of ``results/baselines/follow_gains.json``.
"""

from __future__ import annotations

import argparse
import platform
import time

import cv2

from sb3_avt.baselines.box_controller import load_gains
from sb3_avt.baselines.follow_controller import DEFAULT_FOLLOW_GAINS, load_follow_controller
from sb3_avt.baselines.two_stage import TwoStageTracker
from sb3_avt.envs import TRACKER, parallel_env
from sb3_avt.evaluation.trackers import DEFAULT_GAINS, FOLLOW_TRACKERS


def _tracker(name: str) -> TwoStageTracker:
    if name in FOLLOW_TRACKERS:
        return TwoStageTracker(name, load_follow_controller(DEFAULT_FOLLOW_GAINS))
    return TwoStageTracker(name, *load_gains(DEFAULT_GAINS, name))


def cost(name: str, distractors: int, steps: int) -> tuple[float, float]:
    """``(env step, tracker act)`` CPU ms per step over ``steps`` steps of Nav-``distractors``."""
    env = parallel_env(
        num_distractors=distractors, scripted=("target", "distractor"), observation="image", image_size=120
    )
    tracker = _tracker(name)
    env_cpu = act_cpu = 0.0
    obs: dict = {}
    for t in range(steps):
        if not env.agents or t == 0:
            obs, _ = env.reset(seed=t)
            tracker.reset([TRACKER])
            tracker.observe_reset(env)
        c0 = time.process_time()
        action = tracker.act({TRACKER: obs[TRACKER]})
        c1 = time.process_time()
        obs, *_ = env.step(action)
        env_cpu += time.process_time() - c1
        act_cpu += c1 - c0
    env.close()
    return 1e3 * env_cpu / steps, 1e3 * act_cpu / steps


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--trackers", nargs="+", default=["kcf", "csrt", "nanotrack", "oracle"])
    args = p.parse_args()
    cv2.setNumThreads(1)
    print(f"{platform.processor() or platform.machine()}, {args.steps} steps per case, CPU ms per step")
    print("| setting | tracker | env step | tracker act | total |\n|---|---|---|---|---|")
    for distractors in (0, 4):
        for name in args.trackers:
            env_ms, act_ms = cost(name, distractors, args.steps)
            print(
                f"| Nav-{distractors} | {name} | {env_ms:.2f} | {act_ms:.2f} | {env_ms + act_ms:.2f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
