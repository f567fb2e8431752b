"""Hostile files: SB3 zips and ``policy.pth`` carrying pickles, and manifests that point out of the pool.

Every hostile input is built here. A pickle payload would create a sentinel file when unpickled;
each test checks the sentinel never appears, and that a pool never deletes or writes a file outside
its own folder.
"""

from __future__ import annotations

import base64
import hashlib
import io
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_avt.adversarial_test import main as adversarial_main
from sb3_avt.envs.observations import state_space
from sb3_avt.evaluate import main as evaluate_main
from sb3_avt.pool.untrusted import load_untrusted_policy, sb3_algorithm
from sb3_avt.pool.zoo import MANIFEST, Zoo, ZooError


class _Payload:
    """Unpickling it calls ``open(path, "w")``: the sentinel appears iff a pickle was run."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def _pickled(sentinel: Path) -> str:
    return base64.b64encode(pickle.dumps(_Payload(sentinel))).decode()


def _rewrite(src: Path, dst: Path, members: dict[str, bytes]) -> Path:
    """A copy of the zip ``src`` at ``dst`` with ``members`` replaced."""
    with zipfile.ZipFile(src) as z:
        contents = {name: z.read(name) for name in z.namelist()}
    contents.update(members)
    with zipfile.ZipFile(dst, "w") as z:
        for name, data in contents.items():
            z.writestr(name, data)
    return dst


def _with_data(src: Path, dst: Path, **entries: object) -> Path:
    """A copy of the SB3 zip ``src`` whose ``data`` JSON has ``entries`` replaced."""
    with zipfile.ZipFile(src) as z:
        data = json.loads(z.read("data"))
    data.update(entries)
    return _rewrite(src, dst, {"data": json.dumps(data).encode()})


@pytest.fixture()
def saved(tmp_path: Path, meta_model):
    """A tracker saved with SB3's ``model.save``, the model, and the sentinel path (absent)."""
    model = meta_model("tracker", 3)
    path = tmp_path / "tracker.zip"
    model.save(path)
    sentinel = tmp_path / "sentinel"
    pickle.loads(base64.b64decode(_pickled(sentinel)))  # the payload is live: unpickled, it fires
    assert sentinel.exists()
    sentinel.unlink()
    return path, model, sentinel


def _one_error_line(err: str, prog: str) -> str:
    """The argparse error line of ``err``, checked to be the only line besides the usage."""
    lines = err.strip().splitlines()
    assert "Traceback" not in err and "weights_only=False" not in err
    assert lines[-1].startswith(f"{prog}: error: ")
    assert [line for line in lines if not line.startswith(("usage:", " "))] == [lines[-1]]
    return lines[-1]


# ----------------------------------------------------------------------------- SB3 zips
def test_plain_sb3_zip_loads_without_unpickling(saved, tmp_path: Path) -> None:
    path, model, sentinel = saved
    hostile = _with_data(
        path, tmp_path / "extra.zip", lr_schedule={":type:": "x", ":serialized:": _pickled(sentinel)}
    )
    for file in (path, hostile):  # a payload in an entry the policy does not need is never read
        policy = load_untrusted_policy(file)
        assert type(policy) is type(model.policy) and sb3_algorithm(policy) == "RecurrentPPO"
        assert (
            policy.observation_space == model.observation_space and policy.action_space == model.action_space
        )
        saved_state = model.policy.state_dict()
        assert all(th.equal(saved_state[k], v) for k, v in policy.state_dict().items())
        obs = {k: np.zeros((1, *s.shape), dtype=s.dtype) for k, s in state_space().spaces.items()}
        assert np.array_equal(
            policy.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
        )
    assert not policy.training
    assert not sentinel.exists()


def test_policy_class_without_methods_is_found_by_its_attributes(tmp_path: Path) -> None:
    from sb3_avt.policies.fast_recurrent import FastMultiInputLstmPolicy, FastRecurrentPPO
    from sb3_avt.policies.meta import meta_policy_kwargs

    model = FastRecurrentPPO(
        "MultiInputLstmPolicy",
        None,  # type: ignore[arg-type]
        n_steps=8,
        batch_size=8,
        policy_kwargs=meta_policy_kwargs("tracker"),
        seed=0,
        _init_setup_model=False,
    )
    model.observation_space, model.action_space, model.n_envs = state_space(), spaces.Discrete(7), 1
    model._setup_model()
    model.save(tmp_path / "fast.zip")
    policy = load_untrusted_policy(tmp_path / "fast.zip")
    assert type(policy) is FastMultiInputLstmPolicy  # it defines no method of its own to name it
    assert all(th.equal(model.policy.state_dict()[k], v) for k, v in policy.state_dict().items())


def test_pool_entry_still_loads(saved, tmp_path: Path) -> None:
    _, model, _ = saved
    zoo = Zoo.create(tmp_path / "pool")
    entry = zoo.add("tracker", model, 10, optimizer=False)
    policy = zoo.load_policy(entry)
    assert all(th.equal(model.policy.state_dict()[k], v) for k, v in policy.state_dict().items())


@pytest.mark.parametrize(
    ("key", "message"),
    [
        ("observation_space", "its observation_space is described only by a pickle"),
        ("action_space", "its action_space is described only by a pickle"),
        ("policy_class", "its policy class is described only by a pickle"),
        ("policy_kwargs", "its policy_kwargs are described only by a pickle"),
    ],
)
def test_zip_described_only_by_a_pickle_is_refused(saved, tmp_path: Path, key: str, message: str) -> None:
    path, _, sentinel = saved
    hostile = _with_data(
        path, tmp_path / "hostile.zip", **{key: {":type:": "x", ":serialized:": _pickled(sentinel)}}
    )
    with pytest.raises(ZooError, match=message) as info:
        load_untrusted_policy(hostile)
    assert "\n" not in str(info.value) and "Zoo.add" in str(info.value)
    assert not sentinel.exists()


def test_refused_spaces_can_be_given_and_must_agree(saved, tmp_path: Path) -> None:
    path, model, sentinel = saved
    payload = {":type:": "<class 'gymnasium.spaces.dict.Dict'>", ":serialized:": _pickled(sentinel)}
    hostile = _with_data(path, tmp_path / "hostile.zip", observation_space=payload)
    policy = load_untrusted_policy(hostile, observation_space=state_space(), action_space=spaces.Discrete(7))
    assert policy.observation_space == state_space()
    with pytest.raises(ZooError, match=r"its action_space is Discrete\(7\), but Discrete\(5\) was given"):
        load_untrusted_policy(path, action_space=spaces.Discrete(5))
    assert not sentinel.exists()


def test_classes_outside_the_allow_list_are_refused(saved, tmp_path: Path) -> None:
    path, _, sentinel = saved
    evil_class = {
        ":type:": "x",
        ":serialized:": _pickled(sentinel),
        "__module__": "os",
        "f": "<function system.f at 0x1>",
    }
    with pytest.raises(ZooError, match="policy class 'os.system' is not allow-listed"):
        load_untrusted_policy(_with_data(path, tmp_path / "a.zip", policy_class=evil_class))
    kwargs = {
        ":type:": "<class 'dict'>",
        ":serialized:": _pickled(sentinel),
        "activation_fn": "<class 'os.system'>",
    }
    with pytest.raises(ZooError, match="policy_kwargs class 'os.system' is not allow-listed"):
        load_untrusted_policy(_with_data(path, tmp_path / "b.zip", policy_kwargs=kwargs))
    assert not sentinel.exists()


def test_policy_pth_with_a_pickle_is_refused_in_one_line(saved, tmp_path: Path) -> None:
    path, model, sentinel = saved
    buffer = io.BytesIO()
    th.save({**model.policy.state_dict(), "extra": _Payload(sentinel)}, buffer)
    hostile = _rewrite(path, tmp_path / "hostile.zip", {"policy.pth": buffer.getvalue()})
    with pytest.raises(ZooError, match="policy.pth holds a pickled io.open besides tensors") as info:
        load_untrusted_policy(hostile)
    assert "\n" not in str(info.value) and "weights_only=False" not in str(info.value)
    assert info.value.__cause__ is None and info.value.__suppress_context__
    zoo = Zoo.create(tmp_path / "pool")  # the pool reads its files with the same code
    entry = zoo.add("tracker", model, 10, optimizer=False)
    zoo_file = zoo.path_of(entry)
    _rewrite(hostile, zoo_file, {})
    manifest = json.loads((zoo.root / MANIFEST).read_text())
    manifest["entries"][0]["sha256"] = hashlib.sha256(zoo_file.read_bytes()).hexdigest()
    manifest["entries"][0]["size"] = zoo_file.stat().st_size
    (zoo.root / MANIFEST).write_text(json.dumps(manifest))
    zoo = Zoo.open(zoo.root)
    with pytest.raises(ZooError, match="policy.pth holds a pickled io.open") as info:
        zoo.load_policy(zoo.latest("tracker"))
    assert "\n" not in str(info.value)
    assert not sentinel.exists()


@pytest.mark.parametrize("entry_point", ["evaluate", "adversarial_test"])
def test_command_lines_refuse_a_hostile_zip(saved, tmp_path: Path, capsys, entry_point: str) -> None:
    path, _, sentinel = saved
    payload = {":type:": "<class 'gymnasium.spaces.dict.Dict'>", ":serialized:": _pickled(sentinel)}
    hostile = _with_data(path, tmp_path / "hostile.zip", observation_space=payload)
    if entry_point == "evaluate":
        argv, run = (
            ["--model", str(hostile), "--settings", "nav-0", "--episodes", "1", "--no-progress"],
            evaluate_main,
        )
    else:
        pool = Zoo.create(tmp_path / "pool").root
        argv = [
            "--tracker",
            str(hostile),
            "--zoo",
            str(pool),
            "--out",
            str(tmp_path / "out"),
            "--no-progress",
        ]
        run = adversarial_main
    with pytest.raises(SystemExit) as info:
        run(argv)
    assert info.value.code == 2
    line = _one_error_line(capsys.readouterr().err, f"python -m sb3_avt.{entry_point}")
    assert str(hostile) in line and "observation_space is described only by a pickle" in line
    assert not sentinel.exists() and not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------- pools
def _edit_manifest(zoo: Zoo, files: dict[tuple[str, int], str]) -> Zoo:
    """Point the entries ``(role, step)`` of the manifest at other files, as a tampered pool would."""
    manifest = json.loads(zoo.manifest_path.read_text())
    for e in manifest["entries"]:
        e["file"] = files.get((e["role"], e["step"]), e["file"])
    zoo.manifest_path.write_text(json.dumps(manifest))
    return Zoo.open(zoo.root)


@pytest.fixture()
def pool(tmp_path: Path, meta_model):
    """A pool with two target snapshots, and a victim file beside it (outside the pool folder)."""
    zoo = Zoo.create(tmp_path / "pool")
    for step in (0, 100):
        zoo.add("target", meta_model("target", step), step, optimizer=False)
    victim = tmp_path / "victim.zip"
    victim.write_bytes(b"not the pool's")
    return zoo, victim


@pytest.mark.parametrize("where", ["absolute", "dotdot"])
def test_manifest_entries_outside_the_pool_are_never_deleted(pool, meta_model, where: str) -> None:
    zoo, victim = pool
    bad = str(victim) if where == "absolute" else "../victim.zip"
    zoo = _edit_manifest(zoo, {("target", 0): bad, ("target", 100): bad})
    with pytest.raises(ZooError, match="is outside the pool folder"):
        zoo.load_policy(zoo.get("target", 0))
    with pytest.warns(UserWarning, match="outside the pool folder.*unlisted, its file left alone"):
        zoo.remove("target", 0)
    assert [e.step for e in zoo.entries("target")] == [100]
    with pytest.warns(UserWarning, match="outside the pool folder.*unlisted, its file left alone"):
        entry = zoo.add("target", meta_model("target", 7), 100, if_exists="replace", optimizer=False)
    assert zoo.path_of(entry).parent == zoo.root / "target"
    zoo.load_policy(entry)  # the replacement is a proper entry
    assert victim.read_bytes() == b"not the pool's"
    # the files the edited entries listed before, now unlisted: the pool's own, so add() removed them
    assert zoo.clean() == [] and [p.name for p in (zoo.root / "target").iterdir()] == [Path(entry.file).name]
    assert victim.read_bytes() == b"not the pool's"


def test_symlinked_role_folder_is_never_written_or_cleaned(pool, meta_model, tmp_path: Path) -> None:
    zoo, _ = pool
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "distractor-0000000009-aaaaaaaaaaaa.zip").write_bytes(b"someone's")
    (elsewhere / "target-0000000000-000000000000.zip").write_bytes(b"someone else's")
    (zoo.root / "distractor").symlink_to(elsewhere, target_is_directory=True)
    before = sorted(p.name for p in elsewhere.iterdir())
    with pytest.warns(UserWarning, match="'distractor' leads outside the pool folder.*clean\\(\\) skips it"):
        assert zoo.clean() == []
    with pytest.raises(ZooError, match="'distractor' leads outside the pool folder, through a symlink"):
        zoo.add("distractor", meta_model("distractor", 1), 5, optimizer=False)
    assert zoo.entries("distractor") == []
    zoo = _edit_manifest(zoo, {("target", 0): "distractor/target-0000000000-000000000000.zip"})
    with pytest.warns(UserWarning, match="leads outside the pool folder.*unlisted, its file left alone"):
        zoo.remove("target", 0)
    assert sorted(p.name for p in elsewhere.iterdir()) == before
    assert (elsewhere / "target-0000000000-000000000000.zip").read_bytes() == b"someone else's"


def test_a_symlinked_file_is_unlinked_not_its_target(pool, tmp_path: Path) -> None:
    zoo, victim = pool
    link = zoo.root / "target" / "target-0000000050-bbbbbbbbbbbb.zip"  # unlisted: clean() deletes it
    link.symlink_to(victim)
    assert zoo.clean() == [link]
    assert not link.is_symlink() and victim.read_bytes() == b"not the pool's"
    lock = zoo.root / ".lock"  # a lock file that is a symlink is not opened through it
    lock.unlink()
    lock.symlink_to(tmp_path / "created-by-the-lock")
    with pytest.raises(ZooError, match="cannot lock pool"):
        zoo.remove("target", 0)
    assert not (tmp_path / "created-by-the-lock").exists()
    assert [e.step for e in zoo.entries("target")] == [0, 100]
