"""CPU cost of a student update with and without flushing denormal floats (issue 12).

A trained student's activations and gradients drift into float32's subnormal range, which x86
CPUs compute in microcode. This times the backward pass of one ``batch x window`` update of a
freshly built student and of a trained one (a pool or run checkpoint), each with
``torch.set_flush_denormal`` off and on (process CPU time, one thread, median of ``--repeats``).

Usage:
    python benchmarks/bench_denormal.py --checkpoint runs/distill_cpu/checkpoint [--preset cpu]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import torch as th

from sb3_avt.common.machine import describe_cpu
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.models import make_student
from sb3_avt.pool.zoo import Zoo


def update_inputs(policy, batch: int, window: int, rng: np.random.Generator) -> tuple:
    """Random frames, episode starts and zero states for one ``batch x window`` student update."""
    side = policy.observation_space["image"].shape[0]
    images = rng.integers(0, 256, size=(batch * window, side, side, 3), dtype=np.uint8)
    obs, _ = policy.obs_to_tensor({"image": images})
    starts = th.zeros(batch * window)
    starts[::window] = 1.0
    hidden = policy.lstm_actor.hidden_size
    return obs, (th.zeros(1, batch, hidden), th.zeros(1, batch, hidden)), starts


def update_cpu_s(policy, batch: int, window: int, repeats: int, rng: np.random.Generator) -> list[float]:
    """CPU seconds of forward + backward of ``batch`` windows of ``window`` steps, ``repeats`` times."""
    obs, states, starts = update_inputs(policy, batch, window, rng)
    times = []
    for _ in range(repeats):
        began = time.process_time()
        distribution, _ = policy.get_distribution(obs, states, starts)
        policy.zero_grad()
        distribution.distribution.logits.logsumexp(-1).mean().backward()
        times.append(time.process_time() - began)
    return times


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument(
        "--checkpoint", type=Path, required=True, help="a pool (or run checkpoint folder) with a student"
    )
    p.add_argument("--step", type=int, help="the student's step (default: the latest tracker)")
    p.add_argument("--preset", default="cpu", help="the distillation preset of the fresh student")
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args(argv)
    print(f"machine: {describe_cpu()}")  # figures compare only on the same processor
    th.set_num_threads(1)
    config = DistillConfig.from_preset(args.preset)
    zoo = Zoo.open(args.checkpoint)
    entry = zoo.get("tracker", args.step) if args.step is not None else zoo.latest("tracker")
    trained = zoo.load(entry, device="cpu").policy
    fresh = make_student(config, "cpu", seed=0).policy
    batch, window = config.learner.batch_size, config.learner.window
    print(f"{batch} x {window} update, CPU s (median of {args.repeats}); trained: {entry.file}")
    print("| student | flush denormals | CPU s | runs |\n|---|---|---|---|")
    for flush in (False, True):
        th.set_flush_denormal(flush)
        for name, policy in (("fresh", fresh), (f"trained ({entry.step})", trained)):
            runs = update_cpu_s(policy, batch, window, args.repeats, np.random.default_rng(0))
            print(
                f"| {name} | {'on' if flush else 'off'} | {statistics.median(runs):.2f} | "
                + " / ".join(f"{r:.2f}" for r in runs)
                + " |"
            )


if __name__ == "__main__":
    main()
