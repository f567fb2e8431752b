"""End-to-end visual RL baselines (SARL, SARL+, AD-VAT, AD-VAT+) and the "w/o teacher-student" ablation.

    python -m sb3_avt.train_baseline --method sarl --preset quick         # about a minute on a CPU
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

from sb3_avt.baselines.config import METHODS, VisualRLConfig
from sb3_avt.baselines.visual_rl import VisualRLTrainer
from sb3_avt.common.cli import (
    add_config_arguments,
    load_config,
    resume_command,
    run_and_close,
    stage_parser,
    start_wandb,
)
from sb3_avt.common.config_io import to_dict
from sb3_avt.pool.zoo import Entry


def main(argv: list[str] | None = None) -> Entry:
    """Parse, build the trainer, run it with wandb around it; returns the output pool's tracker entry."""
    parser = stage_parser("sb3_avt.train_baseline", __doc__)
    parser.add_argument(
        "--method", choices=list(METHODS), help="the baseline to train (default: the preset's method)"
    )
    add_config_arguments(parser, example="interactions=20000")
    args = parser.parse_args(argv)
    overrides = list(args.overrides) + ([f"method={args.method}"] if args.method else [])
    config = load_config(parser, VisualRLConfig.from_preset, args.preset, overrides, args.print_config)
    try:
        trainer = VisualRLTrainer(config, resume=args.resume, progress=not args.no_progress)
    except ValueError as e:  # no pool for no_teacher, --resume without a run, a run without --resume
        parser.error(str(e))
    log, run = start_wandb(
        config.wandb,
        "sb3_avt-baselines",
        str(config.run_path),
        to_dict(config),
        run_id=trainer.state.get("run_id"),
    )
    trainer.log = log
    entry = run_and_close(trainer, run, resume_command("sb3_avt.train_baseline", argv))
    print(
        f"{config.method}: {trainer.state['interactions']} tracker interactions "
        f"({trainer.state['game_steps']} game steps); tracker: {config.output_pool}/{entry.file}"
    )
    return entry


if __name__ == "__main__":
    main()
