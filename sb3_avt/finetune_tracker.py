"""Stage 1b: fine-tune the meta tracker against opponents drawn from the whole pool.

    python -m sb3_avt.finetune_tracker --preset quick
    python -m sb3_avt.finetune_tracker --preset paper [--resume]

Reads the pool written by ``python -m sb3_avt.train_meta`` (same preset), trains the latest
tracker snapshot (SPEC: 0.5M interactions, lr 5e-4; the paper preset: 4M at discount 0.99, 6 of the 8
games on the scripted Nav-x walkers, 2-4 distractors, the tracker reading its own motion, issue 14) and
adds the result to the pool as the meta tracker (``metrics.meta_tracker = true``), the teacher of
stage 2. With ``finetune.polish.interactions`` above 0 it then fine-tunes that tracker once more
(``run_dir/polish``) and adds the second result as the meta tracker too. The paper preset's polish,
1M more at lr 1e-4 without the entropy bonus, is the fine-tuning that made ``zoo/meta``'s teacher
(step 7M; step 6M is the first fine-tuning's). The first alone: ``--set finetune.polish.interactions=0``.
"""

from __future__ import annotations

from sb3_avt.common.cli import run_stage
from sb3_avt.selfplay.config import MetaConfig
from sb3_avt.selfplay.polish import MetaTrackerFinetune


def main(argv: list[str] | None = None):
    done = run_stage(
        __doc__,
        "sb3_avt-finetune",
        MetaTrackerFinetune,
        argv,
        module="sb3_avt.finetune_tracker",
        config_cls=MetaConfig,
        example="finetune.interactions=96",
    )
    print(f"meta tracker: {done.config.zoo}/{done.result.file} (step {done.result.step})")
    return done.result


if __name__ == "__main__":
    main()
