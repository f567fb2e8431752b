"""Stage 1: train the meta policies (tracker, target, distractors) by alternating self-play.

    python -m sb3_avt.train_meta --preset quick            # minutes
    python -m sb3_avt.train_meta --preset paper            # the SPEC's 2M interactions
    python -m sb3_avt.train_meta --preset paper --resume   # after an interruption
    python -m sb3_avt.train_meta --set selfplay.num_games=4 --set zoo=zoo/mine

The pool of snapshots goes to ``zoo`` (see the config), the run folder (resolved config, command,
git revision, seed, checkpoints, tensorboard logs, wandb offline files) to ``run_dir``. Follow with
``python -m sb3_avt.finetune_tracker`` with the same preset.
"""

from __future__ import annotations

import argparse

from sb3_avt.common.cli import add_config_arguments, start_wandb
from sb3_avt.common.config_io import to_dict
from sb3_avt.selfplay.config import MetaConfig
from sb3_avt.selfplay.trainer import AlternatingSelfPlay


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_config_arguments(parser)
    args = parser.parse_args(argv)
    config = MetaConfig.from_preset(args.preset, args.overrides)
    log, run = start_wandb(config.wandb, "sb3_avt-meta", config.run_dir, to_dict(config))
    trainer = AlternatingSelfPlay(config, resume=args.resume, progress=not args.no_progress, log=log)
    try:
        state = trainer.run()
    finally:
        trainer.close()
        if run is not None:
            run.finish()
    print(
        f"self-play done: {state['interactions']} interactions, {state['phase']} phases; pool: {config.zoo}"
    )
    return state


if __name__ == "__main__":
    main()
