"""Stage 2: distil the meta tracker (teacher, grounded state) into the visual tracker (student) by DAgger.

    python -m sb3_avt.distill --preset quick --set zoo=zoo/meta_quick      # a smoke run, CPU
    python -m sb3_avt.distill --preset paper                               # the SPEC's 2M steps
    python -m sb3_avt.distill --preset paper --resume                      # after an interruption
    python -m sb3_avt.distill --set sampler.num_samplers=0 --set total_steps=2000
    python -m sb3_avt.distill --preset paper --set "game.scripted=[target, distractor]" \
        --set run_dir=runs/distill_no_curriculum                           # ablation: no curriculum
    python -m sb3_avt.distill --preset paper --set student.attention=false \
        --set run_dir=runs/distill_no_attention                            # ablation: no attention
    python -m sb3_avt.distill --preset cpu --set sampler.backend=ray --set sampler.num_samplers=2
    python -m sb3_avt.distill --preset paper --set sampler.backend=ray --ray-address HEAD:6379

Reads the pool of stage 1 (``zoo``: its fine-tuned meta tracker teaches, its target-distractor
teams play), writes the run folder ``run_dir`` (resolved config, command, git revision, seed,
checkpoints, tensorboard, wandb offline files) and adds the final student to the pool as role
``tracker`` with ``metrics.student = true``.
"""

from __future__ import annotations

import argparse
import sys

from sb3_avt.common.cli import run_stage
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.trainer import DaggerTrainer, make_evaluator
from sb3_avt.pool.zoo import Entry, ZooError


def _options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--ray-address",
        help="the Ray cluster to join with sampler.backend=ray (default: RAY_ADDRESS, else a local instance)",
    )


def _trainer(config: DistillConfig, resume: bool, progress: bool) -> DaggerTrainer:
    evaluate = make_evaluator(config) if config.eval_every else None
    return DaggerTrainer(config, resume=resume, progress=progress, evaluate=evaluate)


def main(argv: list[str] | None = None) -> Entry:
    """Parse, build the trainer (checking pool, teacher and config), run, print the student's entry."""
    done = run_stage(
        __doc__,
        "sb3_avt-distill",
        _trainer,
        argv,
        module="sb3_avt.distill",
        config_cls=DistillConfig,
        example="learner.batch_size=16",
        options=_options,
        overrides=lambda args: [f"sampler.ray_address={args.ray_address}"] if args.ray_address else [],
        errors=(ValueError, ZooError, ImportError),  # ImportError: sampler.backend=ray without Ray
    )
    entry, trainer = done.result, done.runner
    print(
        f"student: {done.config.out_zoo or done.config.zoo}/{entry.file} (step {entry.step}, {trainer.steps} steps, "
        f"{trainer.learner.updates} updates)"
    )
    return entry


if __name__ == "__main__":
    main(sys.argv[1:])
