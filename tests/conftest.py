"""Shared fixtures: a private texture cache, and torch and OpenCV set up as every worker is."""

from __future__ import annotations

import os

import pytest


def pytest_configure(config: pytest.Config) -> None:
    os.environ.setdefault("SB3_AVT_CACHE", str(config.rootpath / ".pytest_cache" / "sb3_avt"))
    # As every worker process is (configure_torch: one thread, denormals flushed to zero), so a test's
    # floating-point path does not depend on whether an earlier test called it; OpenCV (the
    # two-stage trackers) likewise on one thread (issue 37).
    import cv2

    from sb3_avt.common.torch_setup import configure_torch

    configure_torch(1)
    cv2.setNumThreads(1)


def _meta_model(role: str, seed: int, range_readings: int = 0, motion: bool = False, actions: int = 7):
    """An untrained meta policy of ``role`` (built without an env: only its spaces matter); a
    tracker may read ``range_readings`` and its ``motion`` (issue 14); ``actions``: the size of its
    action space (the game's is 7; another makes an entry that verifies but cannot play)."""
    from gymnasium import spaces
    from sb3_contrib import RecurrentPPO

    from sb3_avt.envs.observations import state_space
    from sb3_avt.policies.meta import meta_policy_kwargs

    model = RecurrentPPO(
        "MultiInputLstmPolicy",
        None,  # type: ignore[arg-type]
        n_steps=8,
        batch_size=8,
        policy_kwargs=meta_policy_kwargs(role, range_readings, motion),
        seed=seed,
        _init_setup_model=False,
    )
    model.observation_space = state_space(range_readings, motion)
    model.action_space, model.n_envs = spaces.Discrete(actions), 1
    model._setup_model()
    return model


def _tiny_meta(tmp_path, total: int, **extra):
    """A self-play config of a few hundred interactions, its run and pool under ``tmp_path``."""
    from sb3_avt.selfplay.config import MetaConfig

    overrides = [
        f"run_dir={tmp_path / 'run'}",
        f"zoo={tmp_path / 'zoo'}",
        f"selfplay.total_interactions={total}",
        "selfplay.phase_interactions=200",
        "selfplay.snapshot_every=100",
        "selfplay.num_games=2",
        "game.num_distractors=[0, 2]",
        "wandb=disabled",
    ]
    for role in ("tracker", "target", "distractor"):
        overrides += [f"{role}.n_steps=16", f"{role}.batch_size=32", f"{role}.n_epochs=1"]
    return MetaConfig.from_preset("quick", overrides + [f"{k}={v}" for k, v in extra.items()])


@pytest.fixture(scope="session")
def tiny_meta():
    """Factory ``tiny_meta(tmp_path, total, **overrides)`` of tiny self-play configs."""
    return _tiny_meta


def _tiny_finetune(tmp_path, *overrides: str):
    """200 interactions of tiny self-play into ``tmp_path / "zoo"``, then ``finetune_tracker`` with a
    few dozen interactions and ``overrides``; returns the meta tracker's pool entry."""
    from sb3_avt.finetune_tracker import main as finetune
    from sb3_avt.selfplay.trainer import AlternatingSelfPlay

    trainer = AlternatingSelfPlay(_tiny_meta(tmp_path, total=200), progress=False)
    trainer.run()
    trainer.close()
    base = [
        f"run_dir={tmp_path / 'run'}",
        f"zoo={tmp_path / 'zoo'}",
        "wandb=disabled",
        "finetune.num_games=2",
        "tracker.n_steps=16",
        "tracker.batch_size=32",
    ]
    return finetune(["--no-progress"] + [x for o in (*base, *overrides) for x in ("--set", o)])


@pytest.fixture(scope="session")
def tiny_finetune():
    """Factory ``tiny_finetune(tmp_path, *overrides)``: a tiny pool and its fine-tuned meta tracker."""
    return _tiny_finetune


@pytest.fixture(scope="session")
def meta_model():
    """Factory ``meta_model(role, seed)`` of untrained meta policies."""
    return _meta_model


@pytest.fixture(scope="module")
def tiny_pool(tmp_path_factory):
    """Two snapshots of target and distractor, a self-play tracker and a fine-tuned meta tracker."""
    from sb3_avt.pool.zoo import Zoo

    zoo = Zoo.create(tmp_path_factory.mktemp("pool") / "meta")
    for step in (0, 100):
        zoo.add("target", _meta_model("target", step), step, optimizer=False)
        zoo.add("distractor", _meta_model("distractor", step + 1), step, optimizer=False)
    zoo.add("tracker", _meta_model("tracker", 5), 100, optimizer=False)
    zoo.add("tracker", _meta_model("tracker", 6), 150, metrics={"meta_tracker": True}, optimizer=False)
    return zoo
