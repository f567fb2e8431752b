"""``sb3-avt STAGE``: the console script runs each stage's module as ``python -m`` would."""

from __future__ import annotations

import importlib.util
import tomllib
from pathlib import Path

import pytest

from sb3_avt import console

ROOT = Path(__file__).parents[1]


def test_the_console_script_is_declared():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"sb3-avt": "sb3_avt.console:main"}


@pytest.mark.parametrize("name", sorted(console.STAGES))
def test_every_stage_is_a_runnable_module(name):
    module = console.STAGES[name][0]
    spec = importlib.util.find_spec(module)
    assert spec is not None, module
    if spec.submodule_search_locations:  # a package: it needs a __main__
        assert importlib.util.find_spec(f"{module}.__main__") is not None


def test_help_lists_the_stages_and_bad_stages_exit_2(capsys):
    with pytest.raises(SystemExit) as done:
        console.main(["--help"])
    out = capsys.readouterr().out
    assert done.value.code == 0 and all(name in out for name in console.STAGES)
    with pytest.raises(SystemExit) as done:
        console.main(["distil"])
    assert done.value.code == 2
    assert "unknown stage 'distil'; valid: train-meta" in capsys.readouterr().err


def test_a_stage_runs_as_its_module_with_its_arguments(capsys):
    """``sb3-avt distill --print-config`` prints what ``python -m sb3_avt.distill`` prints."""
    with pytest.raises(SystemExit) as done:
        console.main(["distill", "--preset", "cpu", "--print-config"])
    assert done.value.code in (0, None)
    out = capsys.readouterr().out
    assert "conv_lstm_channels: 32" in out and "curriculum:" in out
    with pytest.raises(SystemExit) as done:
        console.main(["distill", "--preset", "nope"])
    assert done.value.code == 2
