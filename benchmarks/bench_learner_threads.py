"""Wall clock of one student update with one and with two torch threads (issue 12, the cpu preset).

The `cpu` preset's learner is the pace-setter of a run on a 2-core machine: its one sampler process
waits for it most of the time. This times forward + backward of one ``batch x window`` update of a
freshly built student (denormals flushed, as every process of the project does), alternating the
thread counts, and prints wall-clock and process CPU seconds per update (median of ``--repeats``).

Usage:
    python benchmarks/bench_learner_threads.py [--preset cpu] [--threads 1 2] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch as th
from bench_denormal import update_inputs  # benchmarks/, next to this script

from sb3_avt.common.machine import describe_cpu
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.models import make_student


def one_update(policy, batch: int, window: int, rng: np.random.Generator) -> tuple[float, float]:
    """Wall and CPU seconds of forward + backward of ``batch`` windows of ``window`` random frames."""
    obs, states, starts = update_inputs(policy, batch, window, rng)
    wall, cpu = time.perf_counter(), time.process_time()
    distribution, _ = policy.get_distribution(obs, states, starts)
    policy.zero_grad()
    distribution.distribution.logits.logsumexp(-1).mean().backward()
    return time.perf_counter() - wall, time.process_time() - cpu


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--preset", default="cpu")
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args(argv)
    print(f"machine: {describe_cpu()}")  # figures compare only on the same processor
    th.set_flush_denormal(True)
    config = DistillConfig.from_preset(args.preset)
    policy = make_student(config, "cpu", seed=0).policy
    batch, window = config.learner.batch_size, config.learner.window
    rng = np.random.default_rng(0)
    runs: dict[int, list[tuple[float, float]]] = {t: [] for t in args.threads}
    one_update(policy, batch, window, rng)  # warm-up
    for _ in range(args.repeats):
        for t in args.threads:
            th.set_num_threads(t)
            runs[t].append(one_update(policy, batch, window, rng))
    print(f"`{args.preset}` student, {batch} x {window} update, median of {args.repeats}")
    print("| torch threads | wall s | CPU s |\n|---|---|---|")
    for t, r in runs.items():
        print(
            f"| {t} | {statistics.median(w for w, _ in r):.2f} | {statistics.median(c for _, c in r):.2f} |"
        )


if __name__ == "__main__":
    main()
