"""Visual RL baselines, tiny: every method end to end, AD-VAT's alternation, attention, resume, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch as th
from sb3_contrib import RecurrentPPO
from stable_baselines3.common.policies import BasePolicy

from sb3_avt.baselines.config import METHODS, VisualRLConfig
from sb3_avt.baselines.visual_rl import VisualRLTrainer
from sb3_avt.common.actors import SB3Actor
from sb3_avt.envs.tracking_env import TrackingParallelEnv
from sb3_avt.pool.zoo import Zoo
from sb3_avt.selfplay.opponents import PoolOpponents
from sb3_avt.train_baseline import main

th.set_num_threads(1)


@pytest.fixture(scope="module")
def pool(tmp_path_factory: pytest.TempPathFactory, meta_model) -> Zoo:
    zoo = Zoo.create(tmp_path_factory.mktemp("pool") / "meta")
    for step in (0, 100):
        zoo.add("target", meta_model("target", step), step, optimizer=False)
        zoo.add("distractor", meta_model("distractor", step + 1), step, optimizer=False)
    return zoo


def tiny(tmp_path: Path, pool: Zoo, method: str, *extra: str) -> list[str]:
    """Overrides of the quick preset for a run of seconds: one game, 10-step episodes, 8-step rollouts."""
    return [
        f"method={method}",
        "interactions=16",
        "num_games=1",
        "image_size=115",
        "max_steps=10",
        "renderer=tiny",
        "device=cpu",
        "wandb=disabled",
        "checkpoint_every=8",
        "phase_interactions=16",
        "target_phase_interactions=16",
        f"zoo={pool.root}",
        f"runs_root={tmp_path / 'runs'}",
        f"pools_root={tmp_path / 'zoo'}",
        "tracker.n_steps=8",
        "tracker.batch_size=8",
        "tracker.n_epochs=1",
        "target.n_steps=8",
        "target.batch_size=8",
        "target.n_epochs=1",
        *extra,
    ]


def _params(module: th.nn.Module) -> dict[str, th.Tensor]:
    return {k: v.detach().clone() for k, v in module.state_dict().items()}


def _same(a: dict[str, th.Tensor], b: dict[str, th.Tensor]) -> bool:
    return all(th.equal(a[k], b[k]) for k in a)


def _acts(config: VisualRLConfig, entry_file: str) -> BasePolicy:
    """The saved tracker loads from the output pool (parameters only) and acts on the game's image."""
    out = Zoo.open(config.out_zoo)
    entry = next(e for e in out.entries("tracker") if e.file == entry_file)
    policy = out.load_policy(entry)
    game = TrackingParallelEnv(config.env_config())
    try:
        obs, _ = game.reset(seed=3)
        assert obs["tracker"].shape == (115, 115, 3)
        action = SB3Actor(policy).act({"tracker": obs["tracker"]})["tracker"]
        assert 0 <= action < 7
    finally:
        game.close()
    return policy


@pytest.mark.parametrize(
    ("method", "attention", "players"),
    [("sarl", False, ["tracker"]), ("sarl+", False, ["tracker"]), ("advat+", False, ["tracker", "target"]),
     ("no_teacher", True, ["tracker", "target", "distractor_0", "distractor_1"])],
)  # fmt: skip
def test_method_trains_saves_and_acts(
    tmp_path: Path, pool: Zoo, method: str, attention: bool, players: list[str]
) -> None:
    config = VisualRLConfig.from_preset("quick", tiny(tmp_path, pool, method))
    trainer = VisualRLTrainer(config, progress=False)
    try:
        assert sorted(trainer.envs["tracker"].games[0].possible_agents) == sorted(players)
        before = _params(trainer.models["tracker"].policy)
        entry = trainer.run()
        assert not _same(before, _params(trainer.models["tracker"].policy))
        if method == "no_teacher":
            opponents = trainer.envs["tracker"].opponents
            assert isinstance(opponents, PoolOpponents) and opponents.drawn
            assert {s["target"] for s in opponents.drawn} <= {0, 100}
    finally:
        trainer.close()
    assert trainer.state["interactions"] >= 16
    assert entry.role == "tracker" and entry.step == trainer.state["interactions"]
    assert entry.metrics["method"] == method and entry.metrics["attention"] is attention
    policy = _acts(config, entry.file)
    core = policy.lstm_actor
    assert core.attention is attention and hasattr(core, "conv_lstm_input") is attention
    assert core.hidden_size == 256 + (12800 if attention else 0)


def test_advat_alternates_learner_and_frozen_roles(
    tmp_path: Path, pool: Zoo, monkeypatch: pytest.MonkeyPatch
) -> None:
    config = VisualRLConfig.from_preset("quick", tiny(tmp_path, pool, "advat", "interactions=32"))
    trainer = VisualRLTrainer(config, progress=False)
    phases: list[tuple[str, dict, dict]] = []
    stock_learn = RecurrentPPO.learn

    def learn(model: RecurrentPPO, *args, **kwargs) -> RecurrentPPO:
        role = next(r for r, m in trainer.models.items() if m is model)
        before = {r: _params(m.policy) for r, m in trainer.models.items()}
        result = stock_learn(model, *args, **kwargs)
        phases.append((role, before, {r: _params(m.policy) for r, m in trainer.models.items()}))
        return result

    monkeypatch.setattr(RecurrentPPO, "learn", learn)  # the models' classes inherit it
    try:
        assert trainer.envs["target"].games[0].possible_agents == ["tracker", "target"]
        entry = trainer.run()
    finally:
        trainer.close()
    assert [role for role, _, _ in phases] == ["tracker", "target", "tracker"]
    for learner, before, after in phases:
        frozen = "target" if learner == "tracker" else "tracker"
        assert not _same(before[learner], after[learner]), f"{learner} did not learn in its phase"
        assert _same(before[frozen], after[frozen]), f"{frozen} changed while frozen"
    state = trainer.state
    assert state["interactions"] == 32 and state["target_interactions"] == 16 and state["game_steps"] == 48
    out = Zoo.open(config.out_zoo)
    assert [e.step for e in out.entries("target")] == [32] and entry.metrics["paper_method"] == "AD-VAT"
    _acts(config, entry.file)


class _StopError(Exception):
    pass


def test_resume_after_a_stop_continues_the_count(tmp_path: Path, pool: Zoo) -> None:
    overrides = tiny(tmp_path, pool, "sarl")
    config = VisualRLConfig.from_preset("quick", overrides)
    with pytest.raises(ValueError, match="no sarl training checkpoint"):
        VisualRLTrainer(config, resume=True, progress=False)

    def stop(figures: dict) -> None:
        raise _StopError(figures)

    trainer = VisualRLTrainer(config, progress=False, log=stop)
    with pytest.raises(_StopError):
        trainer.run()  # stopped at the first checkpoint, 8 interactions in
    trainer.close()
    with pytest.raises(ValueError, match="pass --resume"):
        VisualRLTrainer(config, progress=False)

    args = ["--preset", "quick", "--resume", "--no-progress"]
    entry = main(args + [a for o in overrides for a in ("--set", o)] + ["--set", "interactions=24"])
    assert entry.step == 24 and entry.metrics["interactions"] == 24
    checkpoint = Zoo.open(config.run_dir / "checkpoint").latest("tracker")
    assert checkpoint.step == 24 and checkpoint.metrics["num_timesteps"] == 24
    assert (config.run_dir / "config.yaml").is_file() and (config.run_dir / "tb").is_dir()


def test_presets_and_bad_input(capsys: pytest.CaptureFixture) -> None:
    quick, paper = VisualRLConfig.from_preset("quick"), VisualRLConfig.from_preset("paper")
    assert quick.image_size == 115 and quick.interactions < 1000
    assert (paper.interactions, paper.image_size, paper.augment) == (2_000_000, 120, True)
    assert (paper.tracker.learning_rate, paper.tracker.gamma, paper.tracker.ent_coef) == (1e-3, 0.9, 0.01)
    assert paper.out_zoo == Path("zoo/baselines/sarl")
    plus = VisualRLConfig.from_preset("quick", ["method=sarl+"])
    assert plus.slug == "sarl_plus" and plus.env_config().scripted == ("target", "distractor")
    assert plus.env_config().distractor_range == (2, 2) and quick.env_config().distractor_range == (0, 0)
    assert not quick.use_attention and VisualRLConfig(method="no_teacher").use_attention
    assert VisualRLConfig(method="sarl", attention=True).use_attention
    with pytest.raises(ValueError, match=r"method='a3c' unknown; valid: \['sarl', 'sarl\+'"):
        VisualRLConfig(method="a3c")
    with pytest.raises(ValueError, match="image_size=48.*59..512"):
        VisualRLConfig.from_preset("quick", ["image_size=48"])
    with pytest.raises(ValueError, match="interactions=0 invalid"):
        VisualRLConfig(interactions=0)
    with pytest.raises(ValueError, match="unknown key"):
        VisualRLConfig.from_preset("quick", ["tracker.momentum=1"])
    with pytest.raises(SystemExit):
        main(["--method", "a3c"])
    assert "invalid choice" in capsys.readouterr().err
    assert set(METHODS) == {"sarl", "sarl+", "advat", "advat+", "no_teacher"}
    assert np.isclose(VisualRLConfig(method="advat").target.ent_coef, 0.03)


def test_wall_clock_budget_stops_the_run_and_a_resume_extends_it(tmp_path: Path, pool: Zoo) -> None:
    """``wall_seconds`` stops the tracker's learning mid-phase, is summed over attempts, and is recorded."""
    overrides = tiny(tmp_path, pool, "sarl", "interactions=64", "wall_seconds=10")
    config = VisualRLConfig.from_preset("quick", overrides)
    ticks = iter(range(10**6))  # one second per clock read: the run stops after a few steps

    trainer = VisualRLTrainer(config, progress=False, clock=lambda: float(next(ticks)))
    try:
        entry = trainer.run()
    finally:
        trainer.close()
    first = trainer.state["interactions"]
    assert 0 < first < 64 and trainer.state["wall_seconds"] >= 10
    assert entry.metrics["wall_seconds"] >= 10 and entry.metrics["wall_seconds_budget"] == 10
    assert entry.metrics["cpu_seconds"] > 0 and entry.step == first

    ticks = iter(range(10**6))  # a resume with a larger budget continues from the checkpoint
    config = VisualRLConfig.from_preset("quick", overrides[:-1] + ["wall_seconds=10000"])
    trainer = VisualRLTrainer(config, resume=True, progress=False, clock=lambda: float(next(ticks)))
    try:
        entry = trainer.run()
    finally:
        trainer.close()
    assert trainer.state["interactions"] == 64 and entry.step == 64
    with pytest.raises(ValueError, match="wall_seconds=0 invalid; valid: a positive number or null"):
        VisualRLConfig(wall_seconds=0)
    with pytest.raises(ValueError, match="network.conv_lstm_kernel=4"):
        VisualRLConfig.from_preset("quick", ["network.conv_lstm_kernel=4"])
    cpu = VisualRLConfig.from_preset("cpu", ["method=no_teacher"])
    assert cpu.network.conv_lstm_channels == 32 and cpu.wall_seconds is not None and cpu.use_attention


def test_with_a_cpu_budget_too_the_run_stops_once_both_are_spent(tmp_path: Path, pool: Zoo) -> None:
    """``cpu_seconds`` beside ``wall_seconds``: a run that has used its wall clock but not its CPU
    time (as beside other work) goes on; the cpu preset carries the student run's both."""
    overrides = tiny(tmp_path, pool, "sarl", "interactions=64", "wall_seconds=10", "cpu_seconds=1000000")
    ticks = iter(range(10**6))  # the wall budget alone would stop it after a few steps (test above)
    trainer = VisualRLTrainer(
        VisualRLConfig.from_preset("quick", overrides), progress=False, clock=lambda: float(next(ticks))
    )
    try:
        entry = trainer.run()
    finally:
        trainer.close()
    assert trainer.state["interactions"] == 64 and trainer.state["wall_seconds"] > 10
    assert entry.metrics["cpu_seconds_budget"] == 1000000 and 0 < trainer.time_used() < 1
    with pytest.raises(ValueError, match="cpu_seconds=-1 invalid; valid: a positive number or null"):
        VisualRLConfig(cpu_seconds=-1)
    cpu = VisualRLConfig.from_preset("cpu")
    assert (cpu.wall_seconds, cpu.cpu_seconds) == (4644, 8309)
