"""End-to-end visual RL baselines (SARL, SARL+, AD-VAT, AD-VAT+) and the "w/o teacher-student" ablation.

    python -m sb3_avt.train_baseline --method sarl --preset quick         # seconds (384 interactions)
    python -m sb3_avt.train_baseline --method advat+ --preset paper       # the SPEC's 2M interactions
    python -m sb3_avt.train_baseline --method no_teacher --preset paper --set zoo=zoo/meta
    python -m sb3_avt.train_baseline --method sarl --preset paper --resume   # after an interruption

Methods (see :mod:`sb3_avt.baselines.visual_rl`): ``sarl`` (scripted target, no distractors),
``sarl+`` (and two random-walking distractors), ``advat`` (a target learning adversarially from the
grounded state), ``advat+`` (and two random-walking distractors), ``no_teacher`` (RecurrentPPO on
the student's network with attention, against target-distractor teams drawn from the pool).

The run folder ``<run_dir>/<method>`` keeps the resolved config, command, git revision, seed,
checkpoints, tensorboard logs and wandb offline files; the final tracker goes to the pool
``<out_zoo>/<method>`` as role ``tracker`` with ``metrics["method"]``.
"""

from __future__ import annotations

import argparse

from sb3_avt.baselines.config import METHODS, VisualRLConfig
from sb3_avt.baselines.visual_rl import VisualRLTrainer
from sb3_avt.common.cli import run_stage
from sb3_avt.pool.zoo import Entry


def _options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--method", choices=list(METHODS), help="the baseline to train (default: the preset's method)"
    )


def main(argv: list[str] | None = None) -> Entry:
    """Parse, build the trainer, run it with wandb around it; returns the output pool's tracker entry."""
    done = run_stage(
        __doc__,
        "sb3_avt-baselines",
        VisualRLTrainer,
        argv,
        module="sb3_avt.train_baseline",
        config_cls=VisualRLConfig,
        example="interactions=20000",
        options=_options,
        overrides=lambda args: [f"method={args.method}"] if args.method else [],
    )
    state, config = done.runner.state, done.config
    print(
        f"{config.method}: {state['interactions']} tracker interactions "
        f"({state['game_steps']} game steps); tracker: {config.out_zoo}/{done.result.file}"
    )
    return done.result


if __name__ == "__main__":
    main()
