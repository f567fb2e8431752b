"""The processor record that benchmarks print and run folders keep (issue 37)."""

from __future__ import annotations

import json

from sb3_avt.common.config_io import save_run_info
from sb3_avt.common.machine import cpu_info, describe_cpu

CPUINFO = """processor\t: 0
vendor_id\t: AuthenticAMD
cpu family\t: 25
model name\t: AMD EPYC 7B13
flags\t\t: fpu sse2 avx fma avx2 bmi2

processor\t: 1
vendor_id\t: GenuineIntel
model name\t: another block, not read
flags\t\t: avx512f amx_tile
"""


def test_cpu_info_reads_the_first_processor_and_its_vector_extensions(tmp_path):
    path = tmp_path / "cpuinfo"
    path.write_text(CPUINFO)
    info = cpu_info(path)
    assert (info["vendor"], info["model"], info["family"]) == ("AuthenticAMD", "AMD EPYC 7B13", "25")
    assert info["flags"] == ["avx2", "fma"]  # AVX2 without AVX-512: the second block is not read
    line = describe_cpu(info)
    assert line.startswith("AMD EPYC 7B13 (AuthenticAMD, family 25)")
    assert "vector extensions: avx2 fma;" in line and "torch kernels: " in line


def test_a_missing_cpuinfo_still_describes_the_machine(tmp_path):
    info = cpu_info(tmp_path / "absent")
    assert info["flags"] == [] and info["model"] and info["vendor"]
    assert "vector extensions: none of avx2" in describe_cpu(info)


def test_run_json_keeps_the_processor(tmp_path):
    save_run_info(tmp_path, {"a": 1}, seed=3, argv=["prog"])
    info = json.loads((tmp_path / "run.json").read_text())
    assert info["cpu"] == json.loads(json.dumps(cpu_info())) and info["seed"] == 3
