"""Hostile inputs of issue 41: pool files that are not regular files inside the pool, archive
bombs, oversized manifests, the pool scripts on bad pools, and inputs that used to end in a traceback.

Every test builds its own small pool under ``tmp_path``; nothing takes more than a few seconds.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import time
import zipfile
from pathlib import Path
from types import ModuleType

import pytest

from sb3_avt.evaluate import main as evaluate_main
from sb3_avt.pool import files, zoo_format
from sb3_avt.pool import zoo as zoo_module
from sb3_avt.pool.untrusted import load_untrusted_policy
from sb3_avt.pool.zoo import MANIFEST, Zoo, ZooError

SCRIPTS = Path(__file__).parents[1] / "scripts"


def _script(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _edit(zoo: Zoo, at: int, **fields: object) -> Zoo:
    """Change the fields of the target entry at step ``at`` in the manifest, as a tampered pool would."""
    manifest = json.loads(zoo.manifest_path.read_text())
    for e in manifest["entries"]:
        if e["step"] == at:
            e.update(fields)
    zoo.manifest_path.write_text(json.dumps(manifest))
    return Zoo.open(zoo.root)


def _relisted(zoo: Zoo, step: int) -> Zoo:
    """Record the hash and size of the target file at ``step`` as it now is (a thorough tamperer)."""
    path = zoo.root / zoo.get("target", step).file
    return _edit(zoo, step, sha256=hashlib.sha256(path.read_bytes()).hexdigest(), size=path.stat().st_size)


def _bomb(src: Path, dst: Path, member: str = "policy.pth", size: int = 64 * 2**20) -> Path:
    """A copy of the SB3 zip ``src`` whose ``member`` unpacks to ``size`` zero bytes (packed: ~64 kB)."""
    with zipfile.ZipFile(src) as z:
        contents = {name: z.read(name) for name in z.namelist()}
    contents[member] = bytes(size)
    with zipfile.ZipFile(dst, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name, data in contents.items():
            z.writestr(name, data)
    return dst


def _err_line(capsys: pytest.CaptureFixture) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err.strip().splitlines()[-1]


@pytest.fixture()
def pool(tmp_path: Path, meta_model) -> Zoo:
    """A pool with target snapshots at steps 0 and 100."""
    zoo = Zoo.create(tmp_path / "pool")
    for step in (0, 100):
        zoo.add("target", meta_model("target", step), step, optimizer=False)
    return zoo


def _loaders(zoo: Zoo) -> list:
    entry = zoo.get("target", 0)
    return [zoo.verify, lambda: zoo.load_policy(entry), lambda: zoo.load(entry)]


# ----------------------------------------------------------------------------- item 1: entry files
@pytest.mark.parametrize("target", ["real_zip_outside", "etc_passwd", "dev_zero"])
def test_an_entry_file_that_is_a_symlink_out_of_the_pool_is_refused(
    pool: Zoo, tmp_path: Path, target: str
) -> None:
    path = pool.root / pool.get("target", 0).file
    if target == "real_zip_outside":  # the same bytes, so only where it lies is wrong
        outside = tmp_path / "outside.zip"
        outside.write_bytes(path.read_bytes())
    else:
        outside = Path("/etc/passwd" if target == "etc_passwd" else "/dev/zero")
        if not outside.exists():
            pytest.skip(f"{outside} is absent here")
    path.unlink()
    path.symlink_to(outside)
    for load in _loaders(pool):
        with pytest.raises(ZooError, match="leads outside the folder .* through a symlink") as e:
            load()
        assert "\n" not in str(e.value)


def test_a_symlink_inside_the_pool_still_loads(pool: Zoo) -> None:
    path = pool.root / pool.get("target", 0).file
    moved = pool.root / "target" / "moved.zip"
    path.rename(moved)
    path.symlink_to(moved.name)
    pool.verify()
    pool.load_policy(pool.get("target", 0))


def test_an_entry_file_that_is_a_fifo_is_refused_without_hanging(pool: Zoo) -> None:
    path = pool.root / pool.get("target", 0).file
    path.unlink()
    os.mkfifo(path)
    for load in _loaders(pool):
        with pytest.raises(ZooError, match="at step 0 is a FIFO; valid: an SB3 .zip file"):
            load()


def test_an_entry_file_larger_than_recorded_is_refused_before_it_is_read(
    pool: Zoo, monkeypatch: pytest.MonkeyPatch
) -> None:
    entry = pool.get("target", 0)
    path = pool.root / entry.file
    recorded = path.stat().st_size
    assert entry.size == recorded
    with open(path, "ab") as f:
        f.write(bytes(8 * 2**20))
    read = _count_reads(monkeypatch)
    with pytest.raises(
        ZooError, match=f"at step 0 has {recorded + 8 * 2**20:,} bytes; valid: at most {recorded:,}"
    ):
        pool.load_policy(entry)
    assert sum(read) < 2**16  # the manifest only


def _count_reads(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Bytes of each ``os.read`` from now on (every pool and model file is read with it)."""
    read: list[int] = []
    real = os.read

    def counting(fd: int, n: int) -> bytes:
        chunk = real(fd, n)
        read.append(len(chunk))
        return chunk

    monkeypatch.setattr(files.os, "read", counting)
    return read


def test_no_loader_reads_more_than_the_manifest_declares(pool: Zoo, monkeypatch: pytest.MonkeyPatch) -> None:
    declared = os.path.getsize(pool.manifest_path) + sum(e.size for e in pool.entries())
    for load in _loaders(pool):
        read = _count_reads(monkeypatch)
        Zoo.open(pool.root)  # the manifest
        load()
        assert sum(read) <= 2 * os.path.getsize(pool.manifest_path) + declared  # at most its files, once each
    # an entry of an older pool records no size: it is read up to the bound MAX_FILE_BYTES
    pool = _edit(pool, 0, size=0)
    monkeypatch.setattr(zoo_module, "MAX_FILE_BYTES", 1000)
    with pytest.raises(ZooError, match="valid: at most 1,000"):
        pool.load_policy(pool.get("target", 0))


def test_a_manifest_over_its_limits_is_refused_before_it_is_parsed(
    pool: Zoo, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(zoo_format, "MAX_ENTRIES", 1)
    with pytest.raises(ZooError, match="lists 2 entries; valid: at most 1"):
        Zoo.open(pool.root)
    monkeypatch.undo()
    with open(pool.manifest_path, "r+b") as f:  # a sparse 65 MiB manifest: refused by its size alone
        f.truncate(zoo_module.MAX_MANIFEST_BYTES + 1)
    read = _count_reads(monkeypatch)
    with pytest.raises(
        ZooError, match=f"manifest.json has {zoo_module.MAX_MANIFEST_BYTES + 1:,} bytes; valid"
    ):
        Zoo.open(pool.root)
    assert sum(read) == 0


# ----------------------------------------------------------------------------- item 2: archive bombs
def test_an_archive_bomb_as_model_is_refused_naming_the_member(
    tmp_path: Path, meta_model, capsys: pytest.CaptureFixture
) -> None:
    path = tmp_path / "tracker.zip"
    meta_model("tracker", 3).save(path)
    bomb = _bomb(path, tmp_path / "bomb.zip")
    assert bomb.stat().st_size < 2**20
    with pytest.raises(
        ZooError, match=r"its member 'policy.pth' unpacks to 67,108,864 bytes from [\d,]+; valid"
    ):
        load_untrusted_policy(bomb)
    with pytest.raises(SystemExit) as e:
        evaluate_main(["--model", str(bomb), "--settings", "nav-0", "--episodes", "1", "--no-progress"])
    assert e.value.code == 2
    line = _err_line(capsys)
    assert "'policy.pth' unpacks to 67,108,864 bytes" in line and "pickled" not in line


def test_an_archive_bomb_in_a_pool_is_refused_naming_the_member(pool: Zoo, tmp_path: Path) -> None:
    path = pool.root / pool.get("target", 0).file
    _bomb(path, tmp_path / "bomb.zip", member="policy.pth")
    path.write_bytes((tmp_path / "bomb.zip").read_bytes())
    pool = _relisted(pool, 0)
    for load in _loaders(pool):
        with pytest.raises(ZooError, match="its member 'policy.pth' unpacks to 67,108,864 bytes"):
            load()


def test_a_corrupt_compressed_data_member_is_one_line(tmp_path: Path, meta_model) -> None:
    path = tmp_path / "tracker.zip"
    meta_model("tracker", 3).save(path)
    packed = tmp_path / "packed.zip"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(packed, "w", compression=zipfile.ZIP_DEFLATED) as dst:
        for name in src.namelist():
            dst.writestr(name, src.read(name))
    raw = bytearray(packed.read_bytes())
    with zipfile.ZipFile(packed) as z:
        info = z.getinfo("data")
    start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)
    for i in range(start + 10, start + 60):  # inside the deflate stream
        raw[i] ^= 0x5A
    packed.write_bytes(bytes(raw))
    with pytest.raises(ZooError, match=r"its member 'data' is damaged|its data member is not JSON") as e:
        load_untrusted_policy(packed)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize(
    ("value", "message"),
    [({"__tuple__": 5}, "__tuple__"), ({"__float__": "1e999x"}, "__float__")],
)
def test_malformed_tagged_values_in_policy_kwargs_are_one_line(
    pool: Zoo, tmp_path: Path, meta_model, value: dict, message: str
) -> None:
    pool = _edit(pool, 0, policy_kwargs={**pool.get("target", 0).policy_kwargs, "net_arch": value})
    with pytest.raises(ZooError, match=f"{message}.* is invalid; valid"):
        pool.verify()
    path = tmp_path / "tracker.zip"
    meta_model("tracker", 3).save(path)
    with zipfile.ZipFile(path) as z:
        contents = {name: z.read(name) for name in z.namelist()}
    data = json.loads(contents["data"])
    data["policy_kwargs"] = {"net_arch": value}
    contents["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as z:
        for name, raw in contents.items():
            z.writestr(name, raw)
    with pytest.raises(ZooError, match=f"{message}.* is invalid; valid"):
        load_untrusted_policy(path)


# ----------------------------------------------------------------------------- item 1: pool scripts
def test_copy_entry_refuses_before_writing(pool: Zoo, tmp_path: Path, meta_model, capsys) -> None:
    script = _script("copy_entry")
    dest = Zoo.create(tmp_path / "dest")
    dest.add("target", meta_model("target", 9), 5, optimizer=False)
    before = dest.manifest_path.read_bytes()
    source = _edit(pool, 100, policy="somewhere_else.Policy")  # a class this process does not allow
    (tmp_path / "outside.zip").write_bytes((pool.root / pool.get("target", 0).file).read_bytes())
    link = pool.root / pool.get("target", 0).file
    link.unlink()
    link.symlink_to(tmp_path / "outside.zip")  # the same bytes, outside the source pool
    for step, why in ((100, "'somewhere_else.Policy' is not allow-listed"), (0, "leads outside the folder")):
        with pytest.raises(SystemExit) as e:
            script.main([str(source.root), str(dest.root), "--role", "target", "--step", str(step)])
        assert e.value.code == 2 and why in _err_line(capsys)
        assert dest.manifest_path.read_bytes() == before
        assert sorted(p.name for p in (dest.root / "target").iterdir()) == [
            Path(dest.get("target", 5).file).name
        ]


def test_prune_zoo_keeps_a_file_a_kept_entry_lists(pool: Zoo, capsys) -> None:
    kept = pool.get("target", 0)
    pool = _edit(
        pool, 100, file=kept.file, sha256=kept.sha256, size=kept.size, step=7
    )  # one file, two entries
    _script("prune_zoo").main([str(pool.root), "--every", "100", "--tracker-every", "100"])
    zoo = Zoo.open(pool.root)
    assert [e.step for e in zoo.entries()] == [0]
    zoo.verify()  # its file is still there
    assert "removed 1 entries" in capsys.readouterr().out


def test_prune_zoo_refuses_a_corrupt_pool_and_removes_nothing(pool: Zoo, capsys) -> None:
    (pool.root / pool.get("target", 100).file).write_bytes(b"not a zip")
    before = pool.manifest_path.read_bytes()
    files_before = sorted((pool.root / "target").iterdir())
    with pytest.raises(SystemExit) as e:
        _script("prune_zoo").main([str(pool.root), "--every", "1000", "--tracker-every", "1000"])
    assert e.value.code == 2
    assert "bad entries" in (line := _err_line(capsys)) and line.endswith("nothing removed")
    assert (
        pool.manifest_path.read_bytes() == before and sorted((pool.root / "target").iterdir()) == files_before
    )


@pytest.mark.parametrize("every", ["0", "-5", "x"])
def test_prune_zoo_every_must_be_positive(pool: Zoo, capsys, every: str) -> None:
    with pytest.raises(SystemExit) as e:
        _script("prune_zoo").main([str(pool.root), "--every", every, "--tracker-every", "1"])
    assert e.value.code == 2 and f"{every!r} invalid; valid: a positive int" in _err_line(capsys)


def test_a_pool_path_that_is_a_file_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "pool"
    path.write_text("a file")
    with pytest.raises(ZooError, match="is a file; valid: a folder"):
        Zoo.create(path)
    assert MANIFEST not in os.listdir(tmp_path)


# ----------------------------------------------------------------------------- items 3 and 4: runs
@pytest.mark.parametrize("where", ["zoo_in_run_dir", "run_dir_in_zoo", "same"])
def test_train_meta_refuses_a_pool_and_run_folder_that_overlap(tmp_path: Path, capsys, where: str) -> None:
    from sb3_avt.train_meta import main as train_meta_main

    run_dir, zoo = {
        "zoo_in_run_dir": (tmp_path / "run", tmp_path / "run" / "checkpoint"),
        "run_dir_in_zoo": (tmp_path / "zoo" / "run", tmp_path / "zoo"),
        "same": (tmp_path / "both", tmp_path / "both"),
    }[where]
    with pytest.raises(SystemExit) as e:
        train_meta_main(["--set", f"zoo={zoo}", "--set", f"run_dir={run_dir}", "--no-progress"])
    assert (
        e.value.code == 2
        and "overlap (one is inside the other); valid: two separate folders" in _err_line(capsys)
    )
    assert not run_dir.exists() and not zoo.exists()


@pytest.mark.parametrize("name", ["zoo", "run_dir"])
def test_train_meta_refuses_a_zoo_or_run_dir_that_is_a_file(tmp_path: Path, capsys, name: str) -> None:
    from sb3_avt.train_meta import main as train_meta_main

    folders = {"zoo": tmp_path / "zoo", "run_dir": tmp_path / "run"}
    folders[name].write_text("a file")
    with pytest.raises(SystemExit) as e:
        train_meta_main([*(f"--set={k}={v}" for k, v in folders.items()), "--no-progress"])
    assert e.value.code == 2 and f"{name}='{folders[name]}' is a file; valid: a folder" in _err_line(capsys)
    assert folders[name].read_text() == "a file"


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--seed", "-1"], "'-1' invalid; valid: an int in 0..4294967295"),
        (["--seed", str(2**32)], "invalid; valid: an int in 0..4294967295"),
        (["--out", "{file}/out"], "cannot be written: {file} is not a folder"),
        (["--out", "{folder}"], "is not a regular file (a folder?); valid: a file"),
    ],
)
def test_evaluate_refuses_a_bad_seed_or_out_before_any_episode(
    tmp_path: Path, capsys, option: list[str], message: str
) -> None:
    file, folder = tmp_path / "a_file", tmp_path / "a_folder"
    file.write_text("x")
    folder.mkdir()
    option = [o.format(file=file, folder=folder) for o in option]
    with pytest.raises(SystemExit) as e:
        evaluate_main(["--settings", "nav-0", "--episodes", "1", "--no-progress", *option])
    assert e.value.code == 2 and message.format(file=file) in _err_line(capsys)
    assert file.read_text() == "x"


def test_two_writers_of_one_results_file_lose_no_row(tmp_path: Path) -> None:
    """The second run's read-modify-write waits for the first one's lock, and keeps its rows."""
    import multiprocessing

    from sb3_avt.common.file_lock import locked
    from sb3_avt.measure.results import TableFile

    path = tmp_path / "ours_simple_room.json"
    ctx = multiprocessing.get_context("fork")
    ready, go = ctx.Event(), ctx.Event()
    writer = ctx.Process(target=_write_row_late, args=(path, ready, go))
    writer.start()  # before the lock is taken: a forked child shares the lock's open file otherwise
    assert ready.wait(10)
    with locked(path):
        go.set()  # the writer now reads under the lock, so waits for this one
        time.sleep(0.5)
        TableFile.of({"method": "ours", "rows": {"Nav-0": {"AR": 1.0}}}).write(path)
    writer.join(20)
    assert writer.exitcode == 0
    assert set(TableFile.read(path).rows) == {"Nav-0", "Nav-1"}


def _write_row_late(path: Path, ready, go) -> None:
    from sb3_avt.common.file_lock import locked
    from sb3_avt.measure.results import TableFile

    ready.set()
    go.wait(10)
    with locked(path):
        rows = TableFile.read(path).rows if path.is_file() else {}
        TableFile.of({"method": "ours", "rows": {**rows, "Nav-1": {"AR": 2.0}}}).write(path)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"rows": {"Nav-0": {"AR": float("nan")}}}, "'AR'] = nan invalid; valid: a finite number"),
        ({"rows": {"Nav-0": {"AR": float("inf")}}}, "'AR'] = inf invalid; valid: a finite number"),
        (
            {"rows": {"Nav-0": {"AR": 1.0, "AR_se": -0.5}}},
            "'AR_se'] = -0.5 invalid; valid: a standard error >= 0",
        ),
        ({"rows": {"Nav-0": {"AR": "high"}}}, "'AR'] = 'high' invalid; valid: a finite number"),
        ({"method": "ours | x | y"}, "valid: a name without backticks"),
        ({"method": "ours\n| injected |"}, "valid: a name without backticks"),
        ({"method": "<b>ours</b>"}, "valid: a name without backticks"),
    ],
)
def test_results_files_with_bad_numbers_or_table_syntax_are_refused(
    tmp_path: Path, edit: dict, message: str
) -> None:
    from sb3_avt.measure.results import TableFile, read_document

    table = {**TableFile.of({"method": "ours", "rows": {"Nav-0": {"AR": 1.0}}}).to_dict(), **edit}
    path = tmp_path / "ours_simple_room.json"
    path.write_text(json.dumps(table))  # json writes NaN and Infinity, as a hand-edited file may hold
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("|", r"\|")) as e:
        read_document(path)
    assert "\n" not in str(e.value)
    TableFile.of({"method": "sarl|cpu budget (77 min)", "rows": {"Nav-0": {"AR": 1.0, "AR_se": 0.0}}})


# ----------------------------------------------------------------------------- round 2, second part
def _game_pool(root: Path, meta_model, bad_role: str) -> Zoo:
    """A pool a stage can start from (target, distractor, a self-play and a meta tracker), where the
    ``bad_role`` entry at step 100 has the action space Discrete(5): it verifies, but cannot play."""
    zoo = Zoo.create(root)
    for role in ("target", "distractor", "tracker"):
        zoo.add(role, meta_model(role, 1), 0, optimizer=False)
        zoo.add(role, meta_model(role, 2, actions=5 if role == bad_role else 7), 100, optimizer=False)
    zoo.add("tracker", meta_model("tracker", 3), 150, metrics={"meta_tracker": True}, optimizer=False)
    assert zoo.verify() == []
    return zoo


def _sets(**values: object) -> list[str]:
    return [x for k, v in values.items() for x in ("--set", f"{k}={v}")]


@pytest.mark.parametrize("stage", ["finetune_tracker", "distill", "evaluate"])
@pytest.mark.parametrize("bad_role", ["tracker", "target"])
def test_an_entry_that_verifies_but_cannot_be_built_is_refused_at_the_start(
    tmp_path: Path, meta_model, capsys, stage: str, bad_role: str
) -> None:
    from sb3_avt.distill.__main__ import main as distill_main
    from sb3_avt.finetune_tracker import main as finetune_main

    zoo = _game_pool(tmp_path / "pool", meta_model, bad_role)
    run_dir = tmp_path / "run"
    argv = {
        "finetune_tracker": ["--no-progress", *_sets(zoo=zoo.root, run_dir=run_dir, wandb="disabled")],
        "distill": ["--no-progress", *_sets(zoo=zoo.root, run_dir=run_dir, wandb="disabled")],
        "evaluate": [
            "--zoo",
            str(zoo.root),
            "--pool-tracker",
            "latest",
            "--settings",
            "nav-0",
            "--no-progress",
        ],
    }[stage]
    main = {"finetune_tracker": finetune_main, "distill": distill_main, "evaluate": evaluate_main}[stage]
    with pytest.raises(SystemExit) as e:
        main([*argv, "--episodes", "1"] if stage == "evaluate" else argv)
    line = _err_line(capsys)
    assert e.value.code == 2
    assert f"{bad_role}-0000000100-" in line and f"lists it as {bad_role!r} at step 100" in line
    assert "has action space Discrete(5), but Discrete(7) is the game's (valid)" in line
    assert not run_dir.exists()


def test_a_fresh_run_into_a_pool_claimed_a_moment_ago_refuses(tmp_path: Path, capsys, tiny_meta) -> None:
    """Two fresh runs into one new pool: the first's claim is in the manifest before it writes a
    snapshot, so the second, which finds no entry yet, is refused by the claim, before any work."""
    from sb3_avt.selfplay.trainer import AlternatingSelfPlay
    from sb3_avt.train_meta import main as train_meta_main

    zoo = Zoo.create(tmp_path / "zoo")
    zoo.claim("first-1a2b3c4d")  # the first run, between its claim and its first snapshot
    assert zoo.owner == "first-1a2b3c4d" and len(zoo) == 0
    with pytest.raises(SystemExit) as e:
        train_meta_main(
            ["--no-progress", *_sets(zoo=zoo.root, run_dir=tmp_path / "second", wandb="disabled")]
        )
    line = _err_line(capsys)
    assert e.value.code == 2 and f"pool {zoo.root} is claimed by run first-1a2b3c4d" in line
    assert "pool_mode=append" in line and not (tmp_path / "second").exists()
    assert Zoo.open(zoo.root).owner == "first-1a2b3c4d" and len(zoo) == 0
    # A run refused after its claim (here: a bad entry found later) leaves the pool free again.
    zoo.release("first-1a2b3c4d")
    config = tiny_meta(tmp_path, total=100)
    trainer = AlternatingSelfPlay(config, progress=False)
    trainer.close()
    assert Zoo.open(config.zoo).owner == trainer.run_id
    # A resumed run checks the claim too: a pool another run claimed is never written by two owners.
    data = json.loads((Path(config.zoo) / MANIFEST).read_text())
    (Path(config.zoo) / MANIFEST).write_text(json.dumps({**data, "owner": "other-99999999"}))
    with pytest.raises(
        ValueError, match=r"is claimed by run other-99999999 .* writes into a pool of its own"
    ):
        AlternatingSelfPlay(config, resume=True, progress=False)


def test_two_runs_claiming_one_pool_at_once_get_one_owner(tmp_path: Path) -> None:
    import multiprocessing

    zoo = Zoo.create(tmp_path / "zoo")
    ctx = multiprocessing.get_context("fork")
    go = ctx.Event()
    runs = [ctx.Process(target=_claim_when, args=(zoo.root, f"run{k}-00000000", go)) for k in range(4)]
    for p in runs:
        p.start()
    go.set()
    for p in runs:
        p.join(20)
    assert sorted(p.exitcode for p in runs) == [0, 3, 3, 3]
    assert Zoo.open(zoo.root).owner.startswith("run")


def _claim_when(root: Path, run: str, go) -> None:
    go.wait(10)
    try:
        Zoo.open(root).claim(run)
    except ValueError:
        os._exit(3)
    os._exit(0)


def test_a_jobs_file_whose_stem_cannot_name_a_folder_writes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    from sb3_avt.jobs import main as jobs_main

    monkeypatch.chdir(tmp_path)
    path = tmp_path / "...yaml"
    path.write_text(json.dumps({"jobs": [{"name": "a", "stage": "evaluate", "args": ["--help"]}]}))
    with pytest.raises(SystemExit) as e:
        jobs_main([str(path)])
    assert e.value.code == 2 and "its name '..' cannot name a logs folder" in _err_line(capsys)
    assert sorted(os.listdir(tmp_path)) == ["...yaml"]  # no runs/, no jobs.json, no log


def test_commands_in_job_logs_and_run_json_are_shell_quoted(tmp_path: Path) -> None:
    import dataclasses
    import shlex

    from sb3_avt.common.config_io import resume_config, save_run_info
    from sb3_avt.stages.jobs import Job, run_job

    job = Job("quoted", "evaluate", ("--settings", "nav 0; touch x", "--no-progress"))
    result = run_job(job, str(tmp_path), str(tmp_path / "quoted.log"))
    first = (tmp_path / "quoted.log").read_text().splitlines()[0]
    assert result.returncode == 2 and shlex.split(first.removeprefix("$ ")) == job.command()
    assert not (tmp_path / "x").exists()

    @dataclasses.dataclass
    class Config:
        steps: int = 1

    argv = ["python", "-m", "sb3_avt.train_meta", "--set", "run_dir=a b", "--set", "x=$(y)"]
    save_run_info(tmp_path / "run", Config(), 0, argv)
    resume_config(tmp_path / "run", Config(), argv=[*argv, "--resume"])
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert shlex.split(info["command"]) == argv
    assert shlex.split(info["resumes"][0]["command"]) == [*argv, "--resume"]


@pytest.mark.parametrize(
    "saved",
    [
        {"jobs": "same", "results": [{"name": "a"}]},  # a result without its status
        {"jobs": "same", "results": [{"name": "a", "status": "ok", "colour": 1}]},
        {"jobs": "same"},
        ["not", "an", "object"],
        "{not json",
    ],
)
def test_a_jobs_json_with_a_missing_or_bad_key_is_one_line(tmp_path: Path, capsys, saved: object) -> None:
    from sb3_avt.common.config_io import to_dict
    from sb3_avt.jobs import main as jobs_main
    from sb3_avt.stages.jobs import JobsConfig

    path = tmp_path / "jobs.yaml"
    path.write_text(json.dumps({"jobs": [{"name": "a", "stage": "evaluate", "args": ["--help"]}]}))
    logs = tmp_path / "logs"
    logs.mkdir()
    if isinstance(saved, dict) and saved.get("jobs") == "same":
        saved = {**saved, "jobs": to_dict(JobsConfig.load(path))["jobs"]}
    text = saved if isinstance(saved, str) else json.dumps(saved)
    (logs / "jobs.json").write_text(text)
    with pytest.raises(SystemExit) as e:
        jobs_main([str(path), "--logs", str(logs), "--resume"])
    assert e.value.code == 2 and f"{logs / 'jobs.json'}" in _err_line(capsys)
    assert sorted(os.listdir(logs)) == ["jobs.json"] and (logs / "jobs.json").read_text() == text


def test_the_next_writer_removes_what_a_killed_write_left_and_never_a_listed_file(
    pool: Zoo, meta_model
) -> None:
    root, first = pool.root, pool.get("target", 0)
    listed_tmp = root / "target" / ".tmp-listed.zip"  # a listed file of a temporary's name (hand-made)
    (root / pool.get("target", 100).file).rename(listed_tmp)
    pool = _edit(pool, 100, file="target/.tmp-listed.zip")
    data = (root / first.file).read_bytes()
    orphan = root / "target" / f"target-0000000200-{hashlib.sha256(data).hexdigest()[:12]}.zip"
    left = {
        root / ".tmp-dead.json": b"{",  # a manifest write killed before its os.replace
        root / "target" / ".tmp-dead.zip": b"partial",  # a checkpoint killed while saved
        orphan: data,  # moved into place, killed before it was listed
        root / "target" / "target-0000000300-000000000000.zip": data,  # its name's hash is not its own
        root / "target" / "notes.txt": b"mine",
        root / ".tmp-live.json": b"{",  # newer than the writer's lock: a live writer's
    }
    for path, content in left.items():
        path.write_bytes(content)
        later = time.time() + (3600 if path.name == ".tmp-live.json" else -3600)
        os.utime(path, (later, later))
    with pytest.warns(
        UserWarning, match=r"found 2 temporary files and 1 unlisted checkpoints .* 2 files no entry"
    ):
        assert pool.verify() == []  # verify reports, removes nothing
    assert all(p.exists() for p in left)
    with pytest.warns(UserWarning, match=r"removed 2 temporary files and 1 unlisted checkpoints"):
        pool.add("target", meta_model("target", 4), 400, optimizer=False)
    gone = {root / ".tmp-dead.json", root / "target" / ".tmp-dead.zip", orphan}
    assert not any(p.exists() for p in gone) and all(p.exists() for p in set(left) - gone)
    assert listed_tmp.is_file() and (root / first.file).is_file()
    assert [e.step for e in pool.entries()] == [0, 100, 400]
    assert Zoo.open(root).verify(raise_errors=False) == []


def test_two_evaluate_runs_into_one_out_keep_both_settings(tmp_path: Path) -> None:
    from sb3_avt.measure.results import load_results

    out = tmp_path / "new" / "follower.json"  # its folder is made
    common = [
        "--tracker",
        "follower",
        "--episodes",
        "1",
        "--max-steps",
        "5",
        "--no-progress",
        "--out",
        str(out),
    ]
    evaluate_main(["--settings", "nav-0", *common])
    evaluate_main(["--settings", "nav-1", *common])  # an existing --out file is fine, and kept
    assert set(load_results(out)[0]) == {"nav-0", "nav-1"}
    evaluate_main(["--settings", "nav-1", "--seed", "3", *common])  # another evaluation replaces it
    assert set(load_results(out)[0]) == {"nav-1"}
    assert (out.parent / ".follower.json.lock").exists()  # the read-modify-write ran under the lock


@pytest.mark.parametrize(
    ("module", "argv"),
    [
        ("sb3_avt.compare", ["results/a.json", "--out", "{folder}"]),
        ("sb3_avt.baselines.tune", ["--out", "{folder}"]),
        ("sb3_avt.reporting.curves", ["runs/a", "--out", "{folder}"]),
        ("sb3_avt.demo", ["--out", "{file}"]),
        ("sb3_avt.adversarial_test", ["--out", "{file}"]),
        ("sb3_avt.evaluate", ["--tracker", "follower", "--out", "{folder}"]),
    ],
)
def test_every_out_is_checked_before_any_work(tmp_path: Path, capsys, module: str, argv: list[str]) -> None:
    import importlib

    file, folder = tmp_path / "a_file", tmp_path / "a_folder"
    file.write_text("x")
    folder.mkdir()
    main = importlib.import_module(module).main
    with pytest.raises(SystemExit) as e:
        main([a.format(file=file, folder=folder) for a in argv])
    line = _err_line(capsys)
    assert e.value.code == 2 and "--out=" in line and ("valid: a folder" in line or "valid: a file" in line)
    assert file.read_text() == "x" and os.listdir(folder) == []
