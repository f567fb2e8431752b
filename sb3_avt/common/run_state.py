"""Resumable run state: ``state.json`` beside a private zoo of the run's latest models."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sb3_avt.common.config_io import write_atomic

if TYPE_CHECKING:
    from sb3_avt.selfplay.zoo import Zoo

STATE_FILE = "state.json"


def open_run_state(run_dir: Path, resume: bool, fresh: dict[str, Any], what: str) -> dict[str, Any]:
    """The run state in ``run_dir``: loaded with ``resume``, else ``fresh``; never overwrites a run."""
    path = run_dir / STATE_FILE
    if resume and not path.exists():
        raise ValueError(
            f"--resume: no {what} checkpoint in {run_dir} ({STATE_FILE} missing); start without --resume"
        )
    if not resume and path.exists():
        raise ValueError(
            f"{run_dir} already holds a {what} run; pass --resume to continue it or choose another run_dir"
        )
    return json.loads(path.read_text()) if resume else dict(fresh)


def save_run_checkpoint(
    checkpoints: Zoo, models: dict[str, Any], step: int, state: dict[str, Any], run_dir: Path
) -> None:
    """Save ``models`` at ``step`` (dropping older checkpoints), then ``state``, so it never names missing models."""
    for role, model in models.items():
        checkpoints.add(role, model, step, metrics={"num_timesteps": int(model.num_timesteps)})
        for old in checkpoints.entries(role)[:-1]:
            checkpoints.remove(role, old.step)
    write_atomic(run_dir / STATE_FILE, json.dumps(state, indent=2) + "\n")


def resume_model(checkpoints: Zoo, role: str, env: Any, run_dir: Path, **kwargs: Any) -> Any:
    """The run's last checkpoint of ``role`` on ``env``, with its timestep count and tensorboard folder."""
    entry = checkpoints.latest(role)
    model = checkpoints.load(entry, env=env, **kwargs)
    model.num_timesteps = int(entry.metrics.get("num_timesteps", 0))
    model.tensorboard_log = str(Path(run_dir) / "tb")
    return model
