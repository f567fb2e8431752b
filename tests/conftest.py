"""Shared fixtures: a private texture cache and one thread per test process."""

from __future__ import annotations

import os

import pytest


def pytest_configure(config: pytest.Config) -> None:
    os.environ.setdefault("SB3_AVT_CACHE", str(config.rootpath / ".pytest_cache" / "sb3_avt"))
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover - torch is a dependency
        pass
