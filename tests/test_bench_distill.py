"""benchmarks/bench_distill.py: the projection's arithmetic, and a tiny run printing the table."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
POOL = ROOT / "zoo" / "meta"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_distill", ROOT / "benchmarks" / "bench_distill.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop(spec.name, None)


def test_projection_arithmetic(bench):
    p = bench.project(
        2_000_000,
        0.005,
        0.02,
        step_s=0.05,
        update_s=9.0,
        batch_s=0.05,
        student_step_s=0.03,
        cores=2,
        num_samplers=4,
    )
    assert (p.min_updates, p.max_updates) == (10_000, 40_000)
    assert p.sampler_cpu_s == pytest.approx(100_000.0)
    # (sampling 100,000 + 10,000 updates x 9.05 s) / 2 cores
    assert p.cpu_wall_min_s == pytest.approx(95_250.0)
    # 40,000 x 9.05 s on the learner's one thread exceeds the packed figure
    assert p.cpu_wall_max_s == pytest.approx(362_000.0)
    # GPU learner: (100,000 + 40,000 x 0.05) / 2; then the student's 0.03 s a step leaves the CPU too
    assert p.gpu_wall_s == pytest.approx(51_000.0)
    assert p.gpu_student_wall_s == pytest.approx(21_000.0)
    assert p.needed_steps_per_s == pytest.approx(2_000_000 / 14_400)


def test_projection_samplers_bound_by_their_count(bench):
    p = bench.project(1000, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, cores=4, num_samplers=1)
    assert p.cpu_wall_min_s == pytest.approx(1000.0)  # one sampler uses one core of four
    assert p.min_updates == p.max_updates == 0


@pytest.mark.parametrize(
    "kwargs",
    [
        {"cores": 0},
        {"min_updates_per_step": 0.03},  # above the maximum
        {"student_step_s": 0.2},  # more than the whole step
        {"update_s": -1.0},
    ],
)
def test_projection_refuses_bad_input(bench, kwargs):
    base = {
        "total_steps": 100,
        "min_updates_per_step": 0.005,
        "max_updates_per_step": 0.02,
        "step_s": 0.1,
        "update_s": 1.0,
        "batch_s": 0.01,
        "student_step_s": 0.05,
        "cores": 2,
        "num_samplers": 4,
    }
    with pytest.raises(ValueError):
        bench.project(**{**base, **kwargs})


def test_raw_size_of_the_paper_buffer(bench):
    memory = bench.BufferMemory(500, 500, (120, 120, 3), 1, 1, 5000.0, [5000.0], 0, 0, 0, 0.0)
    assert memory.raw_bytes == 500 * 500 * 120 * 120 * 3
    assert memory.raw_bytes / 2**30 == pytest.approx(10.06, abs=0.01)
    assert memory.compression == pytest.approx(43_200 / 5000)


@pytest.mark.skipif(
    not (POOL / "manifest.json").is_file(), reason="needs the pool zoo/meta (teacher, opponents)"
)
def test_quick_run_prints_the_table(bench, capsys):
    bench.main(["--quick", "--zoo", str(POOL)])
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert "| case | median (wall clock) | runs (wall clock) | median (process CPU time) |" in lines
    rows = [line for line in lines if line.startswith("| ")]
    assert len(rows) == 1 + 2 + len(bench.PARTS) + 4 + 4  # header, steps/s and ms, parts, learner, buffer
    steps_per_s = float(rows[1].split("|")[2].replace(",", ""))
    assert math.isfinite(steps_per_s) and steps_per_s > 0
    assert all(len(row.split("|")) == 6 for row in rows)  # four columns everywhere
    assert out.count("Projection of the paper budget from") == 2  # wall clock and CPU time
    assert out.count("(2,000,000 sampler steps, 4 samplers") == 2
    assert "i.e. 10,000..40,000 updates" in out
