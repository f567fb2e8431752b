"""Keep freed memory in the process's heap: a DAgger learner step's page faults, gone (issue 38).

A learner update allocates the same large temporaries (frames, activations, gradients) every time.
With glibc's defaults they are ``mmap``-ed and handed back to the kernel when freed (or the heap's
top is trimmed), so the next update faults every page in afresh: about 120K minor faults and 0.18
system-seconds an update for the ``cpu`` preset's student (BENCHMARKS.md, issue 38). Raising glibc's
trim threshold, mmap threshold and top pad keeps them in the heap; the process's memory then stays
at its high-water mark, which a learner reaches on its first update anyway.

glibc reads these from ``MALLOC_*_`` environment variables only when a process starts, so a user
would have to export them before ``python -m sb3_avt.distill``; :func:`keep_freed_memory` sets the
same parameters at run time with ``mallopt(3)``, from the process itself. It does nothing off glibc
(macOS, musl) and never fails a run: it reports what it set.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import platform

#: ``mallopt`` parameters (glibc's ``malloc.h``).
M_TRIM_THRESHOLD, M_TOP_PAD, M_MMAP_THRESHOLD = -1, -2, -3
#: The largest mmap threshold older glibc accepts on 64-bit (``DEFAULT_MMAP_THRESHOLD_MAX``, 32 MiB),
#: tried when the first value is refused.
MMAP_THRESHOLD_MAX = 32 * 1024 * 1024
#: What is set, each value tried in turn: never trim, (almost) never mmap, grow the heap 1 GiB at a time.
SETTINGS = {
    "M_TRIM_THRESHOLD": (M_TRIM_THRESHOLD, (2**31 - 1,)),
    "M_MMAP_THRESHOLD": (M_MMAP_THRESHOLD, (2**31 - 1, MMAP_THRESHOLD_MAX)),
    "M_TOP_PAD": (M_TOP_PAD, (1024**3,)),
}


def keep_freed_memory() -> dict[str, bool]:
    """Set :data:`SETTINGS` with glibc's ``mallopt``; returns which ones were accepted (empty off glibc)."""
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        return {}
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return {}
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    return {name: any(mallopt(param, v) for v in values) for name, (param, values) in SETTINGS.items()}
