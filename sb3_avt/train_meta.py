"""Stage 1: train the meta policies (tracker, target, distractors) by alternating self-play.

    python -m sb3_avt.train_meta --preset quick            # a smoke run
    python -m sb3_avt.train_meta --preset paper            # the SPEC's 2M interactions
    python -m sb3_avt.train_meta --preset paper --resume   # after an interruption
    python -m sb3_avt.train_meta --set selfplay.num_games=4 --set zoo=zoo/mine

The pool of snapshots goes to ``zoo`` (see the config), the run folder (resolved config, command,
git revision, seed, checkpoints, tensorboard logs, wandb offline files) to ``run_dir``. Follow with
``python -m sb3_avt.finetune_tracker`` with the same preset.
"""

from __future__ import annotations

from sb3_avt.common.cli import run_stage
from sb3_avt.selfplay.config import MetaConfig
from sb3_avt.selfplay.trainer import AlternatingSelfPlay


def main(argv: list[str] | None = None) -> dict:
    done = run_stage(
        __doc__, "sb3_avt-meta", AlternatingSelfPlay, argv, module="sb3_avt.train_meta", config_cls=MetaConfig
    )
    state = done.result
    print(
        f"self-play done: {state['interactions']} interactions, {state['phase']} phases; pool: {done.config.zoo}"
    )
    return state


if __name__ == "__main__":
    main()
