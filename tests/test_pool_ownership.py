"""Runs that share a pool never replace or delete each other's entries (issue 13, item 3)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch as th

from sb3_avt.common.run_state import new_run_id, open_run_state, run_id
from sb3_avt.distill.__main__ import main as distill
from sb3_avt.pool.zoo import Zoo, ZooError
from sb3_avt.selfplay.trainer import AlternatingSelfPlay

th.set_num_threads(1)


def _files(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` (but the manifest), by relative path."""
    return {
        p.relative_to(root).as_posix(): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file() and p.name != "manifest.json"
    }


def _kept(before: list, pool: Zoo) -> None:
    """Every entry of ``before`` is still listed, with the same file and hash, and its file is there."""
    now = {(e.role, e.step): e for e in pool.entries()}
    for e in before:
        assert (e.role, e.step) in now, f"{e.role}@{e.step} of run {e.run!r} was lost"
        assert now[e.role, e.step].sha256 == e.sha256 and now[e.role, e.step].run == e.run
        assert (pool.root / e.file).is_file()


def test_entries_remember_their_run_and_are_never_replaced_or_removed_by_another(tmp_path, meta_model):
    pool = Zoo.create(tmp_path / "pool")
    mine = pool.add("target", meta_model("target", 0), 100, run="a-1", optimizer=False)
    assert mine.run == "a-1" and pool.get("target", 100).run == "a-1"
    assert json.loads(pool.manifest_path.read_text())["entries"][0]["run"] == "a-1"
    files = _files(pool.root)
    with pytest.raises(
        ZooError, match=r"'target' at step 100 was written by run a-1, not by this run \(b-2\)"
    ):
        pool.add("target", meta_model("target", 1), 100, run="b-2", optimizer=False)
    with pytest.raises(ZooError, match="never removes another run's entry"):
        pool.remove("target", 100, run="b-2")
    assert _files(pool.root) == files and pool.get("target", 100).sha256 == mine.sha256
    assert pool.free_step("target", 100, "b-2") == 101 and pool.free_step("target", 100, "a-1") == 100
    # The run itself may replace its own entry (a resumed run re-training a step).
    again = pool.add("target", meta_model("target", 2), 100, run="a-1", optimizer=False)
    assert again.sha256 != mine.sha256 and not (pool.root / mine.file).exists()
    pool.add("target", meta_model("target", 3), 101, run="b-2", optimizer=False)
    assert pool.runs() == {"a-1": 1, "b-2": 1}
    assert pool.free_step(("target", "distractor"), 100, "c-3") == 102


def test_a_pool_written_before_run_ids_loads_and_its_entries_are_protected(tmp_path, meta_model):
    pool = Zoo.create(tmp_path / "pool")
    pool.add("target", meta_model("target", 0), 0, optimizer=False)
    data = json.loads(pool.manifest_path.read_text())
    for entry in data["entries"]:
        del entry["run"]  # as an older version wrote it
    pool.manifest_path.write_text(json.dumps(data))
    old = Zoo.open(tmp_path / "pool")
    assert old.get("target", 0).run == "" and old.verify() == []
    with pytest.raises(ZooError, match="written by another run \\(an entry without a run id\\)"):
        old.add("target", meta_model("target", 1), 0, run="new-1", optimizer=False)
    data["entries"][0]["run"] = 5
    pool.manifest_path.write_text(json.dumps(data))
    with pytest.raises(ZooError, match="run = 5 is invalid; valid: str"):
        Zoo.open(tmp_path / "pool")


def test_a_fresh_run_gets_an_id_and_a_resumed_run_keeps_it(tmp_path):
    state = open_run_state(tmp_path / "exp", False, {"steps": 0}, "test")
    assert run_id(state).startswith("exp-") and len(run_id(state)) == len("exp-") + 8
    assert new_run_id(tmp_path / "exp") != run_id(state)
    (tmp_path / "exp").mkdir()
    (tmp_path / "exp" / "state.json").write_text(json.dumps(state))
    assert run_id(open_run_state(tmp_path / "exp", True, {}, "test")) == run_id(state)
    assert run_id({"steps": 3}) == ""  # a run started before run ids


def test_two_self_play_runs_into_one_pool(tmp_path, tiny_meta):
    first = tiny_meta(tmp_path / "a", total=200)
    trainer = AlternatingSelfPlay(first, progress=False)
    trainer.run()
    trainer.close()
    pool = Zoo.open(first.zoo)
    before, files = pool.entries(), _files(pool.root)
    assert {e.run for e in before} == {trainer.run_id}
    # A second fresh run (another run_dir, the same pool) is refused before it writes anything.
    second = tiny_meta(tmp_path / "b", total=200, zoo=first.zoo)
    with pytest.raises(
        ValueError, match=rf"pool {pool.root} holds entries of other runs \(run {trainer.run_id}: 9\)"
    ) as err:
        AlternatingSelfPlay(second, progress=False)
    assert "\n" not in str(err.value) and "pool_mode=append" in str(err.value)
    assert not Path(second.run_dir).exists() and _files(pool.root) == files
    # Told to share the pool, it trains beside the first run's entries and replaces none of them.
    shared = tiny_meta(tmp_path / "b", total=200, zoo=first.zoo, pool_mode="append")
    other = AlternatingSelfPlay(shared, progress=False)
    other.run()
    other.close()
    _kept(before, pool)
    theirs = [e for e in pool.entries() if e.run == other.run_id]
    assert theirs and {e.step for e in theirs} == {101, 201}  # 100 and 200 were taken; step 0 skipped
    assert {e.metrics["interactions"] for e in theirs} == {100, 200}
    with pytest.raises(ValueError, match="pool_mode='shared' invalid; valid: \\['own', 'append'\\]"):
        tiny_meta(tmp_path / "c", total=200, pool_mode="shared")


def test_finetuning_twice_keeps_both_meta_trackers(tmp_path, tiny_meta):
    from sb3_avt.finetune_tracker import main as finetune

    config = tiny_meta(tmp_path, total=200)
    trainer = AlternatingSelfPlay(config, progress=False)
    trainer.run()
    trainer.close()
    common = ["wandb=disabled", "finetune.interactions=32", "finetune.num_games=2", "tracker.n_steps=16"]
    common += ["tracker.batch_size=32", f"zoo={tmp_path / 'zoo'}"]
    entries = []
    for name in ("ft1", "ft2"):
        sets = [*common, f"run_dir={tmp_path / name}"]
        entries.append(finetune(["--no-progress"] + [x for s in sets for x in ("--set", s)]))
    first, second = entries
    assert first.metrics["meta_tracker"] and second.metrics["meta_tracker"]
    assert second.step == first.step + 1 and first.run != second.run
    pool = Zoo.open(tmp_path / "zoo")
    assert [e.step for e in pool.entries("tracker") if e.metrics.get("meta_tracker")] == [
        first.step,
        second.step,
    ]
    assert second.metrics["start_step"] == 200  # from the self-play tracker, not the first meta tracker


def test_two_distillation_runs_keep_both_students(tmp_path, tiny_pool):
    before = tiny_pool.entries()
    students = []
    for name in ("s1", "s2"):
        sets = {
            "zoo": tiny_pool.root,
            "run_dir": tmp_path / name,
            "total_steps": 6,
            "checkpoint_every": 6,
            "wandb": "disabled",
            "game.max_steps": 6,
            "game.renderer": "tiny",
            "student.attention": False,
            "sampler.num_samplers": 0,
            "sampler.games_per_sampler": 1,
            "learner.batch_size": 1,
            "learner.window": 3,
            "learner.learning_starts": 1,
            "learner.device": "cpu",
        }
        students.append(
            distill(["--no-progress"] + [x for k, v in sets.items() for x in ("--set", f"{k}={v}")])
        )
    first, second = students
    assert first.metrics["student"] and second.metrics["student"] and first.run != second.run
    assert second.step == first.step + 1  # the same step was taken by the first run's student
    _kept([*before, first], tiny_pool)
