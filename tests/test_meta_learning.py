"""The quick preset's recipe learns: a tracker trained briefly is clearly better than a random policy.

Margins (issue 37): 80K interactions of the tracker alone, then 20 Nav-1 episodes (seed 5) of it and
of a random tracker, measured for training seeds 0-4 on AVX-512 and on AVX2 kernels
(``ATEN_CPU_CAPABILITY=avx2 MKL_ENABLE_INSTRUCTIONS=AVX2 ONEDNN_MAX_CPU_ISA=AVX2``) of a 2-core AMD
EPYC. The random tracker's EL is 95. The trained trackers' EL was 382-500 for seeds 0, 1, 2 and 4,
and 209 (AVX-512) / 298 (AVX2) for seed 3, a run that barely learned (SR 0.05 / 0.15): the smallest
gain over random was 114 steps, so the bar of 50 steps has a 2.3x margin; another processor is a
new draw of the same kind. The AR gain over random was 16 to 252, too near zero at its worst to
assert with a margin, so AR is only printed. Seed 0 (this test's) gained 287 steps (AVX-512) and
332 (AVX2).
"""

from __future__ import annotations

import numpy as np
import pytest

from sb3_avt.common.actors import RandomActor
from sb3_avt.envs import EnvConfig
from sb3_avt.envs.constants import NUM_ACTIONS
from sb3_avt.evaluation.batched import evaluate_batched
from sb3_avt.evaluation.meta import meta_tracker_entry, sb3_tracker
from sb3_avt.measure.metrics import summarise
from sb3_avt.pool.zoo import Zoo
from sb3_avt.selfplay.config import MetaConfig
from sb3_avt.selfplay.trainer import AlternatingSelfPlay


@pytest.mark.slow
def test_quick_recipe_beats_random(tmp_path):
    config = MetaConfig.from_preset(
        "quick",
        [
            f"run_dir={tmp_path / 'run'}",
            f"zoo={tmp_path / 'zoo'}",
            "wandb=disabled",
            "selfplay.total_interactions=80000",
            "selfplay.phase_interactions=80000",
            "selfplay.order=[tracker]",
        ],
    )
    trainer = AlternatingSelfPlay(config, progress=False)
    trainer.run()
    trainer.close()
    zoo = Zoo.open(config.zoo)
    nav1 = EnvConfig(num_distractors=1, scripted=("target", "distractor"))
    trained = summarise(
        evaluate_batched(sb3_tracker(zoo, meta_tracker_entry(zoo)), nav1, 20, seed=5, progress=False)
    )
    random = summarise(
        evaluate_batched(RandomActor(np.random.default_rng(0), NUM_ACTIONS), nav1, 20, seed=5, progress=False)
    )
    print(
        f"trained EL {trained['EL']:.0f} AR {trained['AR']:.0f}; random EL {random['EL']:.0f} AR {random['AR']:.0f}"
    )
    assert trained["EL"] > random["EL"] + 50, (trained, random)
