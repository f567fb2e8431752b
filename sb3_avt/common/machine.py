"""Which processor a figure came from: vendor, model, vector extensions, torch's kernels.

The development machine and CI are not always the same processor (an Intel Xeon on some sessions,
an AMD EPYC with or without AVX-512 on others). oneDNN and MKL pick other kernels on each, and a
seeded training run follows another floating-point path, so a timing or a learned figure is only
comparable with one measured on the same processor. Every benchmark prints :func:`describe_cpu`'s
line above its table and every run folder's ``run.json`` keeps :func:`cpu_info`.

Linux reads ``/proc/cpuinfo``; elsewhere only :mod:`platform`'s name is known.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path
from typing import Any

#: The vector extensions that decide which kernels oneDNN, MKL and ATen run, in the order printed.
VECTOR_FLAGS = ("avx2", "fma", "avx512f", "avx512_bf16", "avx512_vnni", "amx_tile", "amx_bf16")


def _cpuinfo_fields(text: str) -> dict[str, str]:
    """The first processor's ``key: value`` lines of a ``/proc/cpuinfo`` text."""
    fields: dict[str, str] = {}
    for line in text.splitlines():
        if not line.strip():
            if fields:
                break  # the first processor's block ends at its blank line
            continue
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())
    return fields


def _torch_capability() -> str:
    """The vector kernels ATen dispatches to (``"AVX512"``, ``"AVX2"``, ...), or ``"unknown"``."""
    try:
        import torch

        return str(torch.backends.cpu.get_cpu_capability())
    except (ImportError, AttributeError, RuntimeError):
        return "unknown"


def cpu_info(cpuinfo: str | Path = "/proc/cpuinfo") -> dict[str, Any]:
    """The processor as a JSON-ready dict: ``vendor``, ``model``, ``cores``, ``flags``, ``torch``.

    Args:
        cpuinfo: a ``/proc/cpuinfo`` file (a test passes its own).

    Returns:
        ``flags`` lists which of :data:`VECTOR_FLAGS` the processor has; ``torch`` is the kernel
        level ATen dispatches to (it can be lower than the flags, e.g. under
        ``ATEN_CPU_CAPABILITY=avx2``).
    """
    try:
        fields = _cpuinfo_fields(Path(cpuinfo).read_text(errors="replace"))
    except OSError:
        fields = {}
    flags = set(fields.get("flags", "").split())
    return {
        "vendor": fields.get("vendor_id", platform.machine() or "unknown"),
        "model": fields.get("model name", platform.processor() or "unknown"),
        "family": fields.get("cpu family", ""),
        "cores": os.cpu_count(),
        "flags": [f for f in VECTOR_FLAGS if f in flags],
        "torch": _torch_capability(),
    }


def describe_cpu(info: dict[str, Any] | None = None) -> str:
    """One line for a benchmark header, e.g. ``AMD EPYC (AuthenticAMD, family 26), 2 cores; ...``."""
    info = cpu_info() if info is None else info
    family = f", family {info['family']}" if info.get("family") else ""
    flags = " ".join(info["flags"]) or "none of " + " ".join(VECTOR_FLAGS)
    return (
        f"{info['model']} ({info['vendor']}{family}), {info['cores']} cores; "
        f"vector extensions: {flags}; torch kernels: {info['torch']}"
    )
