"""Results files of evaluations: one JSON layout, written atomically, read back with its version checked."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sb3_avt.common.config_io import write_atomic
from sb3_avt.measure.runner import EvaluationResult

#: Version of the results files written by :func:`save_results`.
FORMAT_VERSION = 1

Results = Mapping[str, EvaluationResult] | Mapping[str, Mapping[str, Any]] | Sequence[EvaluationResult]


def write_json(path: str | Path, data: Any) -> None:
    """``data`` as indented JSON at ``path``, atomically."""
    write_atomic(Path(path), json.dumps(data, indent=2, default=float) + "\n")


def save_results(results: Results, path: str | Path, metadata: Mapping[str, Any] | None = None) -> None:
    """Write evaluation results and ``metadata`` (command, seed, tracker, ...) to one JSON file, atomically.

    The file holds ``{"format_version": 1, "metadata": {...}, "results": {setting: result}}``, each
    result as :meth:`~sb3_avt.measure.runner.EvaluationResult.to_dict` gives it.
    """
    items = results.values() if isinstance(results, Mapping) else results
    payload = {
        "format_version": FORMAT_VERSION,
        "metadata": dict(metadata or {}),
        "results": {r.setting: r.to_dict() for r in items},
    }
    write_json(path, payload)


def load_results(path: str | Path) -> tuple[dict[str, EvaluationResult], dict[str, Any]]:
    """Results keyed by setting, and the metadata, from a file written by :func:`save_results`."""
    payload = json.loads(Path(path).read_text())
    version = payload.get("format_version") if isinstance(payload, dict) else None
    if version != FORMAT_VERSION:
        raise ValueError(f"{path}: results format_version {version!r} not supported; valid: {FORMAT_VERSION}")
    results = {name: EvaluationResult.from_dict(r) for name, r in payload["results"].items()}
    return results, dict(payload.get("metadata", {}))


__all__ = ["FORMAT_VERSION", "Results", "load_results", "save_results", "write_json"]
