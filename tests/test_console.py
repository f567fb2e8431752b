"""``sb3-avt STAGE``: the console script runs each stage's module as ``python -m`` would."""

from __future__ import annotations

import importlib.util
import re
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
    spec = importlib.util.find_spec(console.module(name))
    assert spec is not None, name
    if spec.submodule_search_locations:  # a package: it needs a __main__
        assert importlib.util.find_spec(f"{spec.name}.__main__") is not None


def test_every_entry_point_module_is_a_stage():
    """Each ``sb3_avt/<name>.py`` run as ``python -m`` (and the distill package) is listed."""
    entries = {
        p.stem
        for p in (ROOT / "sb3_avt").glob("*.py")
        if 'if __name__ == "__main__":' in p.read_text() and p.stem != "console"
    }
    assert entries | {"distill"} <= set(console.STAGES), entries - set(console.STAGES)


@pytest.mark.parametrize(
    ("spelling", "module"),
    [
        ("train_meta", "sb3_avt.train_meta"),
        ("train-meta", "sb3_avt.train_meta"),
        ("evaluate-tracker", "sb3_avt.evaluate_tracker"),
        ("compare", "sb3_avt.compare"),
        ("curves", "sb3_avt.curves"),
        ("baselines.tune", "sb3_avt.baselines.tune"),
        ("tune-baselines", "sb3_avt.baselines.tune"),
    ],
)
def test_a_stage_is_named_as_its_module_with_dash_or_underscore(spelling, module):
    assert console.module(spelling) == module


def test_stage_numbers_are_the_readme_sections():
    """A stage listed under "stage N" is run in the README's ``## Stage N`` section."""
    readme = (ROOT / "README.md").read_text()
    sections = dict(re.findall(r"^## Stage (\d+): (.*?)(?=^## )", readme, re.MULTILINE | re.DOTALL))
    numbered = {n: s for n, (s, _) in console.STAGES.items() if s.startswith("stage ")}
    assert numbered, "no numbered stage"
    for name, section in numbered.items():
        number = section.split(":")[0].split()[1]
        assert number in sections, f"README has no '## Stage {number}'"
        title = sections[number].splitlines()[0]
        assert section.split(": ", 1)[1] == title, (section, title)
        assert f"python -m {console.module(name)} " in sections[number], (name, number)


def test_help_lists_the_stages_and_bad_stages_exit_2(capsys):
    with pytest.raises(SystemExit) as done:
        console.main(["--help"])
    out = capsys.readouterr().out
    assert done.value.code == 0 and all(name in out for name in console.STAGES)
    assert all(section in out for section in console.SECTIONS)
    with pytest.raises(SystemExit) as done:
        console.main(["distil"])
    assert done.value.code == 2
    assert capsys.readouterr().err.startswith("sb3-avt: unknown stage 'distil'; valid: train_meta, ")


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


def test_an_underscored_module_name_runs_its_stage(capsys):
    with pytest.raises(SystemExit) as done:
        console.main(["train_meta", "--preset", "quick", "--print-config"])
    assert done.value.code in (0, None) and "selfplay:" in capsys.readouterr().out
