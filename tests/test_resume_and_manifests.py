"""Hostile resumes and pools: a kill inside a checkpoint write, a changed config, malformed manifests.

Every hostile input is built here: failures are injected into one call of a checkpoint write (never
by timing), manifests are edited into each malformed shape, a pool loses its manifest.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pytest
import yaml

from sb3_avt.common import run_state
from sb3_avt.common.config_io import resume_config, save_run_info
from sb3_avt.common.run_state import (
    STATE_FILE,
    checkpoint_entry,
    open_run_state,
    resume_model,
    save_run_checkpoint,
)
from sb3_avt.pool.zoo import MANIFEST, Zoo, ZooError
from sb3_avt.selfplay.trainer import AlternatingSelfPlay

ROLES = ("tracker", "target", "distractor")


def _one_line(error: pytest.ExceptionInfo) -> str:
    text = str(error.value)
    assert "\n" not in text and "Traceback" not in text
    return text


# ----------------------------------------------------------------------------- checkpoint writes
@pytest.fixture(scope="module")
def models(meta_model):
    """Three small models, one per role (their num_timesteps set per write by the tests)."""
    return {role: meta_model(role, k) for k, role in enumerate(ROLES)}


def _write(run_dir: Path, checkpoints: Zoo, models: dict, step: int) -> dict:
    state = {"step": step}
    for model in models.values():
        model.num_timesteps = step
    save_run_checkpoint(checkpoints, models, step, state, run_dir)
    return state


def _resume(run_dir: Path) -> tuple[dict, dict]:
    state = open_run_state(run_dir, True, {}, "test")
    checkpoints = Zoo.open(run_dir / "checkpoint")
    loaded = {r: resume_model(checkpoints, r, None, run_dir, state) for r in ROLES}
    return state, loaded


# Every call of one checkpoint write of the three roles: the three adds, state.json, the removals.
POINTS = ["add tracker", "add target", "add distractor", "write state", "remove tracker", "remove distractor"]


@pytest.mark.parametrize("point", POINTS)
def test_a_kill_anywhere_in_a_checkpoint_write_resumes_one_consistent_set(
    tmp_path: Path, models, monkeypatch: pytest.MonkeyPatch, point: str
) -> None:
    run_dir = tmp_path / "run"
    checkpoints = Zoo.create(run_dir / "checkpoint")
    _write(run_dir, checkpoints, models, 3072)
    verb, what = point.split()
    if verb == "add":
        real = Zoo.add

        def add(self, role, *args, **kwargs):
            if role == what:
                raise KeyboardInterrupt(f"killed while writing {role}")
            return real(self, role, *args, **kwargs)

        monkeypatch.setattr(Zoo, "add", add)
    elif verb == "write":

        def write_atomic(path, text):
            raise KeyboardInterrupt("killed while writing state.json")

        monkeypatch.setattr(run_state, "write_atomic", write_atomic)
    else:
        real_remove = Zoo.remove

        def remove(self, role, step):
            if role == what:
                raise KeyboardInterrupt(f"killed while removing {role}")
            return real_remove(self, role, step)

        monkeypatch.setattr(Zoo, "remove", remove)
    with pytest.raises(KeyboardInterrupt):
        _write(run_dir, checkpoints, models, 3076)
    monkeypatch.undo()

    state, loaded = _resume(run_dir)
    expected = 3076 if verb == "remove" else 3072  # state.json was replaced before the removals
    assert state["step"] == state["checkpoint"]["step"] == expected
    assert {r: m.num_timesteps for r, m in loaded.items()} == dict.fromkeys(ROLES, expected)
    _write(run_dir, checkpoints, models, 3080)  # the next write drops what the kill left over
    assert {r: [e.step for e in checkpoints.entries(r)] for r in ROLES} == dict.fromkeys(ROLES, [3080])
    assert _resume(run_dir)[0]["step"] == 3080


def test_the_issue_mixed_set_is_refused_in_one_line(tmp_path: Path, models) -> None:
    """tracker@3076, target and distractor@3072, state.json at 3072: resume refuses, old or new format."""
    run_dir = tmp_path / "run"
    checkpoints = Zoo.create(run_dir / "checkpoint")
    _write(run_dir, checkpoints, models, 3072)
    checkpoints.add("tracker", models["tracker"], 3076, metrics={"num_timesteps": 3076})
    checkpoints.remove("tracker", 3072)  # what the old write order did before state.json
    with pytest.raises(ValueError, match=r"names 'tracker' at step 3072.*holds no one.*\[3076\]") as e:
        _resume(run_dir)
    assert "cannot resume consistently" in _one_line(e)

    state = json.loads((run_dir / STATE_FILE).read_text())
    del state["checkpoint"]  # a state.json written before sets were named
    (run_dir / STATE_FILE).write_text(json.dumps(state))
    with pytest.raises(
        ValueError,
        match=r"names no checkpoint set and the checkpoints disagree \(.*target@3072, tracker@3076\)",
    ) as e:
        _resume(run_dir)
    _one_line(e)


def test_a_replaced_checkpoint_or_a_malformed_set_is_refused(tmp_path: Path, models) -> None:
    run_dir = tmp_path / "run"
    checkpoints = Zoo.create(run_dir / "checkpoint")
    state = _write(run_dir, checkpoints, models, 10)
    target = models["target"]
    target.policy.action_net.bias.data += 1.0
    try:
        checkpoints.add("target", target, 10)  # same step, other weights: not the set state.json names
    finally:
        target.policy.action_net.bias.data -= 1.0
    with pytest.raises(ValueError, match="names 'target' at step 10.*holds a different one") as e:
        checkpoint_entry(checkpoints, state, "target")
    _one_line(e)
    for bad in ({"step": "10", "files": {}}, 5, {"step": 10, "files": {"tracker": {}}}):
        with pytest.raises(ValueError, match="--resume") as e:
            checkpoint_entry(checkpoints, {"checkpoint": bad}, "target")
        _one_line(e)
    (run_dir / STATE_FILE).write_text("[1, 2")
    with pytest.raises(ValueError, match="is unreadable") as e:
        open_run_state(run_dir, True, {}, "test")
    _one_line(e)


def test_a_tracker_only_run_like_distillation_still_resumes(tmp_path: Path, models) -> None:
    run_dir = tmp_path / "run"
    checkpoints = Zoo.create(run_dir / "checkpoint")
    for step in (5, 9):
        save_run_checkpoint(checkpoints, {"tracker": models["tracker"]}, step, {"steps": step}, run_dir)
    state = open_run_state(run_dir, True, {}, "distillation")
    assert [e.step for e in checkpoints.entries()] == [9]
    assert checkpoints.latest("tracker") == checkpoint_entry(checkpoints, state, "tracker")


# ----------------------------------------------------------------------------- changed configs


@dataclasses.dataclass(frozen=True)
class _Budget:
    total: int = 100
    every: int = 10


@dataclasses.dataclass(frozen=True)
class _Config:
    seed: int = 0
    gamma: float = 0.95
    order: tuple[str, ...] = ("tracker", "target")
    budget: _Budget = dataclasses.field(default_factory=_Budget)
    wandb: str = "offline"


def _saved_run(tmp_path: Path) -> Path:
    run_dir = tmp_path / "run"
    save_run_info(run_dir, _Config(), 0, argv=["first"])
    (run_dir / STATE_FILE).write_text("{}")
    return run_dir


@pytest.mark.parametrize(
    ("change", "listed"),
    [
        (dict(seed=1), "seed 0 -> 1"),
        (dict(gamma=0.9), "gamma 0.95 -> 0.9"),
        (dict(order=("target", "tracker")), "order ['tracker', 'target'] -> ['target', 'tracker']"),
        (dict(budget=_Budget(total=50)), "budget.total 100 -> 50"),  # a budget may grow, not shrink
        (dict(budget=_Budget(total=200, every=5)), "budget.every 10 -> 5"),
    ],
)
def test_a_changed_config_is_refused_in_one_line(tmp_path: Path, change: dict, listed: str) -> None:
    run_dir = _saved_run(tmp_path)
    before = (run_dir / "config.yaml").read_text(), (run_dir / "run.json").read_text()
    config = dataclasses.replace(_Config(), **change)
    with pytest.raises(ValueError) as e:
        open_run_state(run_dir, True, {}, "test", config=config, budget_keys=("budget.total",))
    text = _one_line(e)
    assert listed in text and "only ['budget.total'] may grow" in text and "new run_dir" in text
    assert ((run_dir / "config.yaml").read_text(), (run_dir / "run.json").read_text()) == before


def test_budget_extensions_are_accepted_and_recorded(tmp_path: Path) -> None:
    run_dir = _saved_run(tmp_path)
    same = resume_config(
        run_dir, _Config(wandb="disabled"), ("budget.total",), ignored=("wandb",), argv=["a"]
    )
    assert same == {}
    grown = dataclasses.replace(_Config(), budget=_Budget(total=300))
    state = open_run_state(run_dir, True, {}, "test", config=grown, budget_keys=("budget.total",))
    assert state == {}
    assert yaml.safe_load((run_dir / "config.yaml").read_text())["budget"]["total"] == 300
    info = json.loads((run_dir / "run.json").read_text())
    assert info["command"] == "first" and [r["command"] for r in info["resumes"][:1]] == ["a"]
    assert info["resumes"][-1]["budget"] == {"budget.total": [100, 300]}
    with pytest.raises(ValueError, match="budget.total 300 -> 200"):  # compared with the new config.yaml
        resume_config(run_dir, dataclasses.replace(_Config(), budget=_Budget(total=200)), ("budget.total",))
    (run_dir / "config.yaml").unlink()
    with pytest.raises(ValueError, match="config.yaml is missing") as e:
        resume_config(run_dir, _Config())
    _one_line(e)


def test_a_key_added_since_the_run_began_is_no_change_at_its_default(tmp_path: Path) -> None:
    """A run saved before ``budget.every`` existed resumes with it at its default, not otherwise."""
    run_dir = _saved_run(tmp_path)
    saved = yaml.safe_load((run_dir / "config.yaml").read_text())
    del saved["budget"]["every"], saved["gamma"]
    (run_dir / "config.yaml").write_text(yaml.safe_dump(saved, sort_keys=False))
    assert resume_config(run_dir, _Config(), argv=["a"]) == {}
    with pytest.raises(ValueError, match=r"budget.every None -> 5"):
        resume_config(run_dir, dataclasses.replace(_Config(), budget=_Budget(total=100, every=5)))


def test_self_play_resume_refuses_a_change_and_records_an_extension(tmp_path: Path, tiny_meta) -> None:
    config = tiny_meta(tmp_path, total=300)
    AlternatingSelfPlay(config, progress=False).close()
    with pytest.raises(ValueError, match=r"tracker.gamma 0.95 -> 0.9") as e:
        AlternatingSelfPlay(
            tiny_meta(tmp_path, total=300, **{"tracker.gamma": 0.9}), resume=True, progress=False
        )
    _one_line(e)
    with pytest.raises(ValueError, match=r"seed 0 -> 3"):
        AlternatingSelfPlay(tiny_meta(tmp_path, total=300, seed=3), resume=True, progress=False)
    longer = tiny_meta(tmp_path, total=600, **{"finetune.interactions": 7})  # finetune.*: not self-play's
    AlternatingSelfPlay(longer, resume=True, progress=False).close()
    assert "total_interactions: 600" in (tmp_path / "run" / "config.yaml").read_text()
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["resumes"][-1]["budget"] == {"selfplay.total_interactions": [300, 600]}


# ----------------------------------------------------------------------------- manifests
@pytest.fixture()
def pool(tiny_pool: Zoo, tmp_path: Path) -> Zoo:
    """A private copy of the tiny pool (6 entries: tracker 100, 150, target and distractor 0, 100)."""
    return Zoo.open(shutil.copytree(tiny_pool.root, tmp_path / "meta"))


def _edit(zoo: Zoo, edit) -> None:
    data = json.loads(zoo.manifest_path.read_text())
    data = edit(data)
    zoo.manifest_path.write_text(json.dumps(data))


def _entry(index: int, **fields):
    def edit(data):
        data["entries"][index].update(fields)
        return data

    return edit


def _kwargs(index: int, **kwargs):
    def edit(data):
        data["entries"][index]["policy_kwargs"].update(kwargs)
        return data

    return edit


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: {**d, "entries": 5}, "'entries' must be a list of entries, got 5"),
        (lambda d: d["entries"], "a manifest is a JSON object, got a list"),
        (lambda d: {**d, "format_version": "9"}, r"version='9'; valid: .*an int version 0..1"),
        (lambda d: {**d, "format_version": 9}, r"version=9; valid"),
        (lambda d: {**d, "entries": [*d["entries"], 5]}, r"entry 6 must be a JSON object, got 5"),
        (
            _entry(5, metrics=5),
            r"entry 5 \('distractor' at step 100, .*metrics = 5 is invalid; valid: a JSON object",
        ),
        (_entry(2, policy_kwargs=[]), r"entry 2 .*policy_kwargs = \[\] is invalid"),
        (_entry(3, step=-1), r"entry 3 .*step -1 is invalid; valid: an int >= 0"),
        (_entry(3, step=True), r"entry 3 .*step = True is invalid; valid: int"),
        (_entry(4, role="coach"), r"entry 4 .*role 'coach' is invalid; valid: \['tracker'"),
        (_entry(1, sha256="abc"), r"entry 1 .*sha256 'abc' is invalid; valid: 64 lowercase hex"),
        (_entry(1, file=7), r"entry 1 .*file = 7 is invalid; valid: str"),
        (_entry(0, observation_space=5), r"entry 0 .*observation_space = 5 is invalid"),
        (
            _entry(
                0,
                observation_space={
                    "type": "Box",
                    "shape": [10**6, 10**6],
                    "dtype": "float32",
                    "low": 0,
                    "high": 1,
                },
            ),
            r"entry 0 .*observation_space: .*valid: at most 16777216",
        ),
        (_entry(0, action_space={"type": "Discrete"}), r"entry 0 .*action_space: bad space description"),
        (lambda d: {**d, "entries": [{"role": "target"}]}, r"entry 0 .*lacks fields \['step'"),
        (
            lambda d: {**d, "entries": [d["entries"][0], d["entries"][0]]},
            "entries 0 and 1 both list 'tracker' at step 100",
        ),
    ],
)
def test_malformed_manifests_are_refused_in_one_line(pool: Zoo, edit, match: str) -> None:
    _edit(pool, edit)
    with pytest.raises(ZooError, match=match) as e:
        Zoo.open(pool.root)
    _one_line(e)
    with pytest.raises(ZooError, match=match):
        pool.entries()  # a handle opened before the edit re-reads it the same way


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (_entry(1, file="target"), r"as 'tracker' at step 150 is a folder; valid: an SB3 .zip file"),
        (_kwargs(1, lstm_hidden_size=10**7), r"describes a .* of [\d,]+\.\d MiB .* policy.pth holds"),
        (_kwargs(1, net_arch=[10**6, 10**6]), r"describes a .* MiB of parameters"),
        (_entry(1, policy="this.Zen"), "policy class 'this.Zen' is not allow-listed"),
        (_entry(1, sha256="0" * 64), "is corrupt"),
    ],
)
def test_a_bad_entry_deep_in_a_pool_is_found_before_use(pool: Zoo, edit, match: str) -> None:
    _edit(pool, edit)
    zoo = Zoo.open(pool.root)  # the description is well formed; the file or sizes are not
    with pytest.raises(ZooError, match=match) as e:
        zoo.verify()
    text = _one_line(e)
    assert "has 1 bad entries" in text and "150" in text
    assert len(zoo.verify(raise_errors=False)) == 1
    entry = zoo.get("tracker", 150)
    for load in (zoo.load, zoo.load_policy):  # refused quickly, never allocating the described size
        with pytest.raises(ZooError, match=match):
            load(entry)


def test_a_pool_that_lost_its_manifest_is_never_overwritten(pool: Zoo) -> None:
    files = sorted(p for p in pool.root.rglob("*.zip"))
    pool.manifest_path.unlink()
    with pytest.raises(ZooError, match=r"no manifest.json but holds 6 checkpoint files.*restore it") as e:
        Zoo.create(pool.root)
    _one_line(e)
    assert not (pool.root / MANIFEST).exists() and sorted(pool.root.rglob("*.zip")) == files
    with pytest.raises(ZooError, match="Zoo.create"):
        Zoo.open(pool.root)


def test_training_refuses_a_bad_pool_before_it_starts(pool: Zoo, tmp_path: Path, tiny_meta) -> None:
    bad = pool.root / pool.get("target", 100).file
    bad.write_bytes(bad.read_bytes()[:-10])
    config = dataclasses.replace(tiny_meta(tmp_path, total=300), zoo=str(pool.root))
    with pytest.raises(ZooError, match="has 1 bad entries: .* is corrupt") as e:
        AlternatingSelfPlay(config, progress=False)
    _one_line(e)
    assert not (tmp_path / "run" / STATE_FILE).exists()
    pool.manifest_path.unlink()
    with pytest.raises(ZooError, match="manifest is missing"):
        AlternatingSelfPlay(config, progress=False)
    assert not pool.manifest_path.exists()
