"""The learner's allocator settings (issue 38): freed memory stays in the heap, set from the process itself."""

from __future__ import annotations

import platform
import subprocess
import sys

import pytest

from sb3_avt.common.allocator import keep_freed_memory

GLIBC = platform.system() == "Linux" and platform.libc_ver()[0] == "glibc"

# Allocate, touch and free a 64 MiB buffer 20 times; print the minor page faults of the last 19.
PROGRAM = """
import resource, sys
import numpy as np
from sb3_avt.common.allocator import keep_freed_memory
if sys.argv[1] == "keep":
    assert all(keep_freed_memory().values())
def touch():
    a = np.empty(64 * 1024 * 1024, np.uint8)
    a[::4096] = 1
    del a
touch()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(19):
    touch()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def faults(mode: str) -> int:
    out = subprocess.run([sys.executable, "-c", PROGRAM, mode], capture_output=True, text=True, check=True)
    return int(out.stdout.split()[-1])


@pytest.mark.skipif(not GLIBC, reason="glibc's mallopt")
def test_freed_buffers_are_reused_instead_of_faulted_in_afresh():
    default, kept = faults("default"), faults("keep")
    # mmap-ed afresh each time: at least a fault per 2 MiB (transparent huge pages), 16,384 with 4 KiB pages
    assert default >= 19 * 32
    assert kept <= default / 20


def test_it_reports_what_it_set_and_does_nothing_off_glibc(monkeypatch):
    if GLIBC:
        assert keep_freed_memory() == {"M_TRIM_THRESHOLD": True, "M_MMAP_THRESHOLD": True, "M_TOP_PAD": True}
    monkeypatch.setattr(platform, "system", lambda: "Darwin")
    assert keep_freed_memory() == {}
