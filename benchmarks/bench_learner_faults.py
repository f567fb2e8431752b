"""Page faults and system time of a DAgger learner step (issue 38, item 5), on a preset's student.

Builds the preset's student, a buffer of synthetic episodes of the preset's image side (random
frames; the cost of an update does not depend on the pixels), and times ``--updates`` updates of
``learner.batch_size`` windows of ``learner.window`` steps after ``--warmup`` ones, reading
``resource.getrusage``: minor page faults, system and user CPU seconds per update. Run it once per
allocator setting, e.g.::

    python benchmarks/bench_learner_faults.py --preset cpu
    MALLOC_MMAP_THRESHOLD_=4294967296 MALLOC_TRIM_THRESHOLD_=4294967296 python benchmarks/bench_learner_faults.py
    python benchmarks/bench_learner_faults.py --mallopt   # what distill sets in its own process
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np

from sb3_avt.common.allocator import keep_freed_memory
from sb3_avt.common.machine import describe_cpu
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.distill.buffer import Episode, EpisodeBuffer, compress_frame
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.learner import make_learner
from sb3_avt.distill.models import make_student

MALLOC_KEYS = ("MALLOC_ARENA_MAX", "MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_")


def synthetic_buffer(config: DistillConfig, hidden: int, rng: np.random.Generator) -> EpisodeBuffer:
    side, window = config.game.image_size, config.learner.window
    buffer = EpisodeBuffer(16, window)
    length = 4 * window
    for _ in range(16):
        frames = rng.integers(0, 256, (length, side, side, 3), dtype=np.uint8)
        labels = rng.integers(0, 4, (length, side, side), dtype=np.uint8)
        buffer.add(
            Episode(
                frames=[compress_frame(f) for f in frames],
                frame_shape=(side, side, 3),
                teacher_probs=np.full((length, 7), 1 / 7, np.float32),
                actions=np.zeros(length, np.int8),
                student_actions=np.zeros(length, np.int8),
                episode_starts=np.arange(length) == 0,
                states=np.zeros((4, 2, hidden), np.float16),
                window=window,
                labels=[compress_frame(m) for m in labels] if config.learner.labels else None,
            )
        )
    return buffer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="cpu")
    parser.add_argument("--set", action="append", default=[], dest="overrides")
    parser.add_argument("--updates", type=int, default=10)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument(
        "--mallopt",
        action="store_true",
        help="set the allocator at run time (sb3_avt.common.allocator), as distill does",
    )
    args = parser.parse_args()
    accepted = keep_freed_memory() if args.mallopt else {}
    print(f"machine: {describe_cpu()}")  # figures compare only on the same processor
    configure_torch(args.threads)
    config = DistillConfig.from_preset(args.preset, [*args.overrides, "learner.device=cpu"])
    student = make_student(config, "cpu", seed=0).policy
    learner = make_learner(student, config.learner)
    rng = np.random.default_rng(0)
    buffer = synthetic_buffer(config, student.lstm_actor.hidden_size, rng)
    batches = [buffer.sample(config.learner.batch_size, rng) for _ in range(args.warmup + args.updates)]
    for batch in batches[: args.warmup]:
        learner.update(batch, rng)
    before, wall = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter()
    for batch in batches[args.warmup :]:
        learner.update(batch, rng)
    after, wall = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter() - wall
    n = args.updates
    settings = {k: os.environ[k] for k in MALLOC_KEYS if k in os.environ} or "glibc defaults"
    if args.mallopt:
        settings = f"mallopt at run time {accepted} (environment: {settings})"
    print(f"preset {args.preset} {args.overrides}, {args.threads} thread(s), allocator: {settings}")
    print(
        f"per update: {(after.ru_minflt - before.ru_minflt) / n:,.0f} minor faults, "
        f"{(after.ru_stime - before.ru_stime) / n:.3f} s system, {(after.ru_utime - before.ru_utime) / n:.3f} s user, "
        f"{wall / n:.3f} s wall"
    )


if __name__ == "__main__":
    main()
