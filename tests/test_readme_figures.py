"""The README's figures about what ships stay true: read from the files, not typed by hand (issue 42)."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from sb3_avt.evaluation.meta import meta_tracker_entry
from sb3_avt.pool import open_pool

ROOT = Path(__file__).parents[1]


def test_the_teacher_step_the_readmes_name_is_the_shipped_one():
    """Every "teacher (step NM" of the README and the pool's own "the teacher is ... at step NM"."""
    step = meta_tracker_entry(open_pool("zoo/meta")).step
    patterns = {
        ROOT / "README.md": r"teacher \(step (\d+(?:\.\d+)?)M",
        ROOT / "zoo" / "meta" / "README.md": r"the teacher is the meta tracker at step (\d+(?:\.\d+)?)M",
    }
    for readme, pattern in patterns.items():
        named = re.findall(pattern, " ".join(readme.read_text().split()))
        assert named, f"{readme}: no {pattern!r}"
        assert {float(n) * 1e6 for n in named} == {step}, (readme, named, step)


def test_the_readme_states_no_size_of_the_shipped_models():
    """Sizes change with every shipped model: the README names none (the wheel test reads the files)."""
    text = " ".join((ROOT / "README.md").read_text().split())
    assert not re.search(r"zoo/meta[^.]*\d+ MB", text)


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(), reason="not a git checkout")
@pytest.mark.parametrize("pool", ["zoo/meta_quick", "zoo/baselines_quick/sarl"])
def test_the_quick_presets_pools_are_ignored(pool):
    done = subprocess.run(["git", "check-ignore", "-q", f"{pool}/manifest.json"], cwd=ROOT)
    assert done.returncode == 0, f"{pool} is not ignored by .gitignore"
