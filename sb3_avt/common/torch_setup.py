"""Process-wide torch settings of every entry point and worker: threads, and no denormal floats."""

from __future__ import annotations

import torch as th


def configure_torch(threads: int) -> None:
    """Use ``threads`` intra-op threads and flush denormal (subnormal) floats to zero.

    Why the flush: a trained network's activations and gradients drift into the subnormal range
    (below about 1e-38 in float32), which x86 CPUs compute in microcode at a fraction of the speed.
    A ``cpu``-preset student's 32 x 8 update took 2.2 CPU-s freshly built and 16.8 CPU-s after 160
    updates, 2.2 again with the flush (BENCHMARKS.md). The values flushed are far below anything a
    network's output depends on. ``set_flush_denormal`` is a no-op where the CPU lacks SSE3.
    """
    th.set_num_threads(threads)
    th.set_flush_denormal(True)
