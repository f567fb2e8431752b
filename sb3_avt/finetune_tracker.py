"""Stage 1b: fine-tune the meta tracker against opponents drawn from the whole pool.

    python -m sb3_avt.finetune_tracker --preset quick
    python -m sb3_avt.finetune_tracker --preset paper [--resume]

Reads the pool written by ``python -m sb3_avt.train_meta`` (same preset), trains the latest
tracker snapshot (SPEC: 0.5M interactions, lr 5e-4) and adds the result to the pool as the meta
tracker (``metrics.meta_tracker = true``), the teacher of stage 2.
"""

from __future__ import annotations

import argparse

from sb3_avt.common.cli import add_config_arguments, start_wandb
from sb3_avt.common.config_io import to_dict
from sb3_avt.selfplay.config import MetaConfig
from sb3_avt.selfplay.trainer import TrackerFinetuner


def main(argv: list[str] | None = None):
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_config_arguments(parser)
    args = parser.parse_args(argv)
    config = MetaConfig.from_preset(args.preset, args.overrides)
    log, run = start_wandb(config.wandb, "sb3_avt-finetune", config.run_dir, to_dict(config))
    tuner = TrackerFinetuner(config, resume=args.resume, progress=not args.no_progress, log=log)
    try:
        entry = tuner.run()
    finally:
        tuner.close()
        if run is not None:
            run.finish()
    print(f"meta tracker: {config.zoo}/{entry.file} (step {entry.step})")
    return entry


if __name__ == "__main__":
    main()
