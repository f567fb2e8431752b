"""The wheel carries the shipped models: installed outside the checkout, it plays the demo and evaluates.

The repository's files that go into a wheel are copied to a temporary folder and the wheel is built
there (a build writes ``build/`` and ``*.egg-info`` beside the sources, which must not land in the
checkout), installed with ``pip install --target`` into another temporary folder, and run from a
third, with that folder first on ``PYTHONPATH`` so that it, not the checkout's editable install, is
imported. The dependencies are the test environment's own (``--no-deps``).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).parents[1]


def _run(args: list[str], cwd: Path, env: dict[str, str] | None = None) -> str:
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{args} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel built from a copy of the sources, installed into a folder of its own."""
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPO / name, src / name)
    shutil.copytree(REPO / "zoo" / "meta", src / "zoo" / "meta")
    shutil.copytree(
        REPO / "sb3_avt",
        src / "sb3_avt",
        symlinks=True,  # sb3_avt/zoo stays the link to ../zoo, as in the checkout
        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"),
    )
    dist = tmp_path_factory.mktemp("dist")
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    _run([*pip, "wheel", "--no-deps", "--no-build-isolation", "-w", str(dist), str(src)], cwd=src)
    (wheel,) = dist.glob("sb3_avt-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "sb3_avt/zoo/meta/manifest.json" in names
    assert "sb3_avt/configs/rl_zoo_ppo.yaml" in names  # rl_zoo3's --conf-file sb3_avt.configs.rl_zoo
    assert any(n.startswith("sb3_avt/zoo/meta/tracker/") and n.endswith(".zip") for n in names)
    assert not any(n.startswith("sb3_avt/zoo/") and not n.startswith("sb3_avt/zoo/meta/") for n in names)
    site = tmp_path_factory.mktemp("site")
    _run([*pip, "install", "--no-deps", "--no-index", "--target", str(site), str(wheel)], cwd=dist)
    return site


def test_the_installed_wheel_runs_the_demo_and_evaluates_the_teacher_without_a_clone(
    installed: Path, tmp_path: Path
) -> None:
    env = {**os.environ, "PYTHONPATH": str(installed), "WANDB_MODE": "disabled"}
    where = _run([sys.executable, "-c", "import sb3_avt; print(sb3_avt.__file__)"], tmp_path, env)
    assert Path(where.strip()).is_relative_to(installed)  # the wheel's copy, not the checkout's
    assert not (tmp_path / "zoo").exists()

    out = _run(
        [sys.executable, "-m", "sb3_avt.demo", "--out", "demo", "--steps", "20", "--distractors", "1"],
        tmp_path,
        env,
    )
    assert "demo student (" in out and str(installed) in out  # the shipped student, read from the wheel
    assert (tmp_path / "demo" / "first_person.mp4").is_file()

    _run(
        [sys.executable, "-m", "sb3_avt.evaluate", "--zoo", "zoo/meta", "--settings", "nav-0",
         "--episodes", "1", "--max-steps", "30", "--out", "teacher.json", "--no-progress"],
        tmp_path,
        env,
    )  # fmt: skip
    result = json.loads((tmp_path / "teacher.json").read_text())
    assert result["results"]["nav-0"]["summary"]["episodes"] == 1
    assert "zoo/meta/tracker/" in result["metadata"]["tracker"]
    assert not (tmp_path / "zoo").exists()  # nothing was written beside the user


def readme_snippet(marker: str) -> str:
    """The README's first ``python`` block after the line holding ``marker``."""
    text = (REPO / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text[text.index(marker) :], re.DOTALL)
    assert block is not None, f"no python block after {marker!r} in README.md"
    return block.group(1)


def test_the_readme_safe_loading_snippet_runs_from_an_empty_folder_on_the_wheel(
    installed: Path, tmp_path: Path
) -> None:
    """The README's ``open_pool("zoo/meta")`` + ``predict`` example, verbatim, outside any clone."""
    code = readme_snippet("Loading a shipped model the SB3 way")
    assert 'open_pool("zoo/meta")' in code
    env = {**os.environ, "PYTHONPATH": str(installed), "WANDB_MODE": "disabled"}
    out = _run([sys.executable, "-c", code + "\nprint('pool', zoo.root, 'done', done)"], tmp_path, env)
    assert f"pool {installed}" in out  # the installed copy, not a clone's
    assert out.strip().endswith("done True")  # a whole episode played
    assert not (tmp_path / "zoo").exists()


def test_open_pool_names_the_path_and_what_is_valid(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from sb3_avt.pool import ZooError, open_pool
    from sb3_avt.pool.shipped import shipped_pool

    monkeypatch.chdir(tmp_path)
    assert open_pool("zoo/meta").root == shipped_pool("meta")
    with pytest.raises(ZooError, match=r"^no pool at zoo/typo \(no manifest.json there\); valid: .*zoo/meta"):
        open_pool("zoo/typo")


def test_resolve_pool_prefers_what_exists_and_never_resolves_other_paths(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from sb3_avt.pool.shipped import resolve_pool, shipped_pool

    shipped = shipped_pool("meta")
    assert shipped is not None and (shipped / "manifest.json").is_file()  # the checkout's, via the link
    monkeypatch.chdir(tmp_path)
    assert resolve_pool("zoo/meta") == shipped
    assert resolve_pool("zoo/meta_quick") == Path("zoo/meta_quick")  # not shipped: as typed
    (tmp_path / "zoo" / "meta").mkdir(parents=True)
    assert resolve_pool("zoo/meta") == Path("zoo/meta")  # the user's own pool wins
    with pytest.raises(ValueError, match="no shipped pool 'quick'; valid: \\['meta'\\]"):
        shipped_pool("quick")
