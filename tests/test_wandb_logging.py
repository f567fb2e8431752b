"""SB3's training scalars reach wandb, and a resumed run continues the same wandb run (issue 16, item 2)."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.logger import Logger

from sb3_avt.common.cli import start_wandb, wandb_id
from sb3_avt.common.sb3_logging import LogOutputFormat, attach
from sb3_avt.selfplay.trainer import AlternatingSelfPlay


def test_the_output_format_forwards_numeric_records_with_the_role_prefix():
    calls: list[dict] = []
    logger = Logger(folder=None, output_formats=[])
    attach(logger, calls.append, "tracker/")
    attach(logger, calls.append, "tracker/")  # once per prefix
    attach(logger, None, "target/")  # no wandb: nothing attached
    assert sum(isinstance(f, LogOutputFormat) for f in logger.output_formats) == 1
    logger.record("train/entropy_loss", np.float32(-1.5))
    logger.record("rollout/ep_rew_mean", 12)
    logger.record("train/note", "text")
    logger.record("train/hidden", 3.0, exclude="wandb")
    logger.dump(step=256)
    assert calls == [
        {"tracker/train/entropy_loss": -1.5, "tracker/rollout/ep_rew_mean": 12.0, "tracker/step": 256}
    ]


def test_a_self_play_run_sends_sb3s_scalars_per_role(tmp_path, tiny_meta):
    logged: list[dict] = []
    trainer = AlternatingSelfPlay(tiny_meta(tmp_path, total=400), progress=False)
    trainer.log = logged.append
    trainer.run()
    trainer.close()
    keys = {k for d in logged for k in d}
    assert {"tracker/train/entropy_loss", "tracker/train/value_loss", "tracker/time/fps"} <= keys
    assert "target/time/fps" in keys and "target/step" in keys  # the target's phase, its own prefix
    assert "interactions" in keys  # the snapshot figures are still logged


def test_a_resumed_run_keeps_its_wandb_id(tmp_path):
    ids = []
    for _ in range(2):
        log, run = start_wandb("offline", "sb3_avt-test", str(tmp_path), {"a": 1}, run_id="meta/quick-1a2b")
        log({"x": 1.0})
        ids.append(run.id)
        run.finish()
    assert ids == [wandb_id("meta/quick-1a2b")] * 2 and ids[0] == "meta-quick-1a2b"
    assert start_wandb("disabled", "p", str(tmp_path), {}) == (None, None)
