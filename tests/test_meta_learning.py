"""The quick preset's recipe learns: a tracker trained briefly is clearly better than a random policy."""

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
        evaluate_batched(sb3_tracker(zoo, meta_tracker_entry(zoo)), nav1, 10, seed=5, progress=False)
    )
    random = summarise(
        evaluate_batched(RandomActor(np.random.default_rng(0), NUM_ACTIONS), nav1, 10, seed=5, progress=False)
    )
    assert trained["EL"] > 1.5 * random["EL"], (trained, random)
    assert trained["AR"] > random["AR"] + 50, (trained, random)
