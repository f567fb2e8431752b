"""The meta tracker's second fine-tuning (``finetune.polish``, issue 14): one ``finetune_tracker``
invocation runs both, each phase in its own resumable run, and the paper preset's second phase is
the run that made zoo/meta's teacher."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import torch as th
import yaml

from sb3_avt.common.config_io import config_changes
from sb3_avt.pool.zoo import Zoo
from sb3_avt.selfplay.config import MetaConfig
from sb3_avt.selfplay.polish import MetaTrackerFinetune

ZOO = Path(__file__).resolve().parents[1] / "zoo" / "meta"


def _without(config: dict, *keys: str) -> dict:
    out = yaml.safe_load(yaml.safe_dump(config))
    for key in keys:
        *parents, last = key.split(".")
        node = out
        for p in parents:
            node = node[p]
        node.pop(last, None)
    return out


def test_the_paper_presets_polish_is_the_run_that_made_zoo_metas_teacher():
    """zoo/meta's step-7M teacher was the step-6M meta tracker fine-tuned by
    ``continue_teacher.sh lr1e4_ent0_1m`` (its config: finetune_v4_config.yaml); the paper preset's
    second fine-tuning from that step is the same run, but for where it writes."""
    teacher = Zoo.open(ZOO).get("tracker", 7_000_000)
    assert teacher.metrics["meta_tracker"] and teacher.metrics["start_step"] == 6_000_000
    shipped = yaml.safe_load((ZOO / "finetune_v4_config.yaml").read_text())
    second = MetaConfig.from_preset("paper").polish_config(6_000_000)
    where = ("zoo", "run_dir", "wandb", "finetune.polish")
    # keys added to the config since (e.g. issue 39's clutter readings) count only off their default
    assert config_changes(shipped, second, ignored=where) == {}
    # and the first phase's world is the one the step-6M tracker was fine-tuned in (finetune_v3)
    first = yaml.safe_load((ZOO / "finetune_v3_config.yaml").read_text())
    as_run = MetaConfig.from_preset("paper", ["game.tracker_motion=true", "finetune.tracker_motion=null"])
    assert MetaConfig.from_preset("paper").finetune_env_config() == as_run.finetune_env_config()
    assert first["game"]["tracker_motion"] is True and first["finetune"]["interactions"] == 4_000_000


def test_polish_config_keeps_the_first_phases_but_budget_rate_and_entropy():
    paper = MetaConfig.from_preset("paper")
    second = paper.polish_config(123)
    assert (second.finetune.interactions, second.finetune.learning_rate, second.finetune.ent_coef) == (
        1_000_000,
        1e-4,
        0.0,
    )
    assert second.finetune.start_step == 123 and second.finetune.polish.interactions == 0
    assert second.finetune.gamma == paper.finetune.gamma == 0.99
    assert second.finetune_env_config() == paper.finetune_env_config() and second.game == paper.game
    kept = MetaConfig.from_preset("paper", ["finetune.ent_coef=0.003", "finetune.polish.ent_coef=null"])
    assert kept.polish_config(1).finetune.ent_coef == 0.003
    assert MetaConfig.from_preset("quick").finetune.polish.interactions == 0  # the SPEC's: one phase


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("finetune.polish.interactions=-1", "finetune.polish.interactions=-1 invalid; valid: 0"),
        ("finetune.polish.learning_rate=0", "finetune.polish.learning_rate=0.0 invalid; valid: > 0"),
        ("finetune.polish.ent_coef=-0.1", r"finetune.polish.ent_coef=-0.1 invalid; valid: null or >= 0"),
        ("finetune.polish.epochs=3", r"unknown key 'epochs'; valid: \['ent_coef', 'interactions'"),
    ],
)
def test_bad_polish_values_are_one_line(override, message):
    with pytest.raises(ValueError, match=message):
        MetaConfig.from_preset("paper", [override])


def _runner(tmp_path: Path, pool: Zoo, resume: bool, *overrides: str) -> MetaTrackerFinetune:
    base = [f"zoo={pool.root}", "wandb=disabled", f"run_dir={tmp_path / 'run'}", "finetune.num_games=2"]
    base += ["tracker.n_steps=16", "tracker.batch_size=32", "finetune.interactions=32"]
    config = MetaConfig.from_preset("quick", [*base, *overrides])
    return MetaTrackerFinetune(config, resume=resume, progress=False)


def _run(tmp_path: Path, pool: Zoo, resume: bool, *overrides: str):
    with _runner(tmp_path, pool, resume, *overrides) as runner:
        return runner.run()


def _same(pool: Zoo, a, b, other: Zoo | None = None) -> bool:
    """Whether entries ``a`` of ``pool`` and ``b`` (of ``other``, default ``pool``) hold the same policy."""
    pa, pb = pool.load_policy(a).state_dict(), (other or pool).load_policy(b).state_dict()
    return all(th.equal(x, y) for x, y in zip(pa.values(), pb.values(), strict=True))


def test_two_phases_in_one_run_each_resumable(tmp_path, tiny_pool):
    pool = Zoo.open(shutil.copytree(tiny_pool.root, tmp_path / "pool"))
    polish = ("finetune.polish.interactions=32", "finetune.polish.learning_rate=0.0002")
    second = _run(tmp_path, pool, False, *polish)
    first = pool.get("tracker", 132)  # the latest self-play snapshot (100) + 32
    assert first.metrics["meta_tracker"] and first.metrics["start_step"] == 100
    assert second.step == 164 and second.metrics["meta_tracker"] and second.metrics["start_step"] == 132
    assert second.algorithm_kwargs["learning_rate"] == 0.0002 and second.algorithm_kwargs["ent_coef"] == 0.0
    assert first.algorithm_kwargs["learning_rate"] == 0.0005 and first.run != second.run
    assert not _same(pool, first, second)  # the second phase trained the first's tracker further
    run = tmp_path / "run"
    saved = yaml.safe_load((run / "polish" / "config.yaml").read_text())
    assert saved["finetune"]["start_step"] == 132 and saved["finetune"]["interactions"] == 32
    assert (run / "finetune" / "state.json").exists() and (run / "polish" / "state.json").exists()

    # a fresh run into the same run_dir is refused before anything is trained or written
    entries = [e.file for e in pool.entries("tracker")]
    with pytest.raises(ValueError, match="already holds a second fine-tuning run; pass --resume"):
        _runner(tmp_path, pool, False, *polish)
    assert [e.file for e in pool.entries("tracker")] == entries

    # a resume with more polish continues the second phase; the first only adds its tracker again
    longer = _run(tmp_path, pool, True, "finetune.polish.interactions=64", polish[1])
    assert longer.step == 196 and longer.run == second.run
    assert _same(pool, pool.get("tracker", 132), first) and pool.get("tracker", 132).run == first.run

    # a resume that changes the second phase's config is refused by the second phase
    with pytest.raises(ValueError, match=r"finetune.learning_rate 0.0002 -> 0.0003"):
        _run(tmp_path, pool, True, "finetune.polish.interactions=64", "finetune.polish.learning_rate=0.0003")


def test_without_polish_it_is_the_first_fine_tuning_alone(tmp_path, tiny_pool):
    pool = Zoo.open(shutil.copytree(tiny_pool.root, tmp_path / "pool"))
    entry = _run(tmp_path, pool, False)
    assert entry.step == 132 and entry.metrics["start_step"] == 100
    assert not (tmp_path / "run" / "polish").exists()
    assert [e.step for e in pool.entries("tracker")] == [100, 132, 150]


def test_the_second_phase_is_the_same_run_as_a_fine_tuning_of_its_own(tmp_path, tiny_pool):
    """The second phase, run after the first in one process, trains exactly what a separate
    fine-tuning with its config trains (``continue_teacher.sh``'s way of making the teacher): a
    fine-tuning's draws follow from its seed, not from the process's history."""
    from sb3_avt.selfplay.trainer import TrackerFinetuner

    pool = Zoo.open(shutil.copytree(tiny_pool.root, tmp_path / "pool"))
    second = _run(tmp_path, pool, False, "finetune.polish.interactions=32")
    alone = Zoo.open(shutil.copytree(pool.root, tmp_path / "alone"))
    config = MetaConfig.from_preset(
        "quick",
        [f"zoo={alone.root}", "wandb=disabled", f"run_dir={tmp_path / 'separate'}", "finetune.num_games=2"]
        + ["tracker.n_steps=16", "tracker.batch_size=32", "finetune.interactions=32"]
        + ["finetune.polish.interactions=32"],
    ).polish_config(132)
    with TrackerFinetuner(config, progress=False) as finetuner:
        separate = finetuner.run()
    assert separate.step == 165  # 164 is the first run's
    assert _same(pool, second, alone.get("tracker", 165), alone)


def test_ctrl_c_in_the_second_phase_checkpoints_it_and_the_command_resumes(
    tmp_path, tiny_pool, monkeypatch, capsys
):
    """``python -m sb3_avt.finetune_tracker``: Ctrl-C during the second phase saves its checkpoint
    in ``run_dir/polish`` and prints the command that resumes; that command finishes both phases."""
    import json

    from sb3_avt.finetune_tracker import main
    from sb3_avt.selfplay.trainer import TrackerFinetuner

    pool = shutil.copytree(tiny_pool.root, tmp_path / "pool")
    sets = {
        "zoo": pool,
        "run_dir": tmp_path / "run",
        "wandb": "disabled",
        "finetune.num_games": 2,
        "tracker.n_steps": 16,
        "tracker.batch_size": 32,
        "finetune.interactions": 32,
        "finetune.polish.interactions": 64,
        "selfplay.snapshot_every": 16,
    }
    args = [a for k, v in sets.items() for a in ("--set", f"{k}={v}")] + ["--no-progress"]
    original = TrackerFinetuner._on_interactions

    def interrupted(self, n: int) -> None:
        original(self, n)
        if self.run_dir.name == "polish" and self.state["interactions"] >= 40:
            raise KeyboardInterrupt  # Ctrl-C between two checkpoints of the second phase

    monkeypatch.setattr(TrackerFinetuner, "_on_interactions", interrupted)
    with pytest.raises(SystemExit) as stopped:
        main(args)
    assert stopped.value.code == 130
    err = capsys.readouterr().err
    (line,) = [x for x in err.splitlines() if x.startswith("interrupted:")]
    assert f"checkpoint saved in {tmp_path / 'run' / 'polish'}" in line and line.endswith(" --resume")
    assert json.loads((tmp_path / "run" / "polish" / "state.json").read_text())["interactions"] >= 40
    monkeypatch.setattr(TrackerFinetuner, "_on_interactions", original)
    entry = main([*args, "--resume"])
    assert entry.step == 132 + 64 and entry.metrics["start_step"] == 132
    assert "meta tracker: " in capsys.readouterr().out
