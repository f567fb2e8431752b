"""Resumable run state: ``state.json`` beside a private zoo of the run's latest models.

``state.json`` names the checkpoint set it belongs to (one step, each role's file and sha256), and a
resume loads exactly that set or refuses. A checkpoint write adds every model at the new step, then
replaces ``state.json``, then drops the other steps, so whatever point a kill interrupts it at, the
set that ``state.json`` names is on disk (see :func:`save_run_checkpoint`).

A fresh run gets a run id (``state["run_id"]``, e.g. ``meta_quick-3f9c0a1b``), which it writes into
every pool entry it adds, so that no other run replaces them (see :class:`~sb3_avt.pool.zoo.Zoo`).
"""

from __future__ import annotations

import json
import uuid
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sb3_avt.common.config_io import resume_config, write_atomic

if TYPE_CHECKING:
    from sb3_avt.pool.zoo import Entry, Zoo

STATE_FILE = "state.json"
CHECKPOINT_KEY = "checkpoint"  # the set state.json belongs to: {"step": int, "files": {role: {...}}}
RUN_ID_KEY = "run_id"


def new_run_id(run_dir: Path) -> str:
    """A fresh run's id: the run folder's name and 8 random hex digits (unique across machines)."""
    return f"{run_dir.name or 'run'}-{uuid.uuid4().hex[:8]}"


def run_id(state: dict[str, Any]) -> str:
    """The run id of a run state (``""`` for a run started before runs had ids)."""
    value = state.get(RUN_ID_KEY, "")
    return value if isinstance(value, str) else ""


def open_run_state(
    run_dir: Path,
    resume: bool,
    fresh: dict[str, Any],
    what: str,
    config: Any = None,
    budget_keys: Sequence[str] = (),
    ignored: Sequence[str] = (),
) -> dict[str, Any]:
    """The run state in ``run_dir``: loaded with ``resume``, else ``fresh``; never overwrites a run.

    Args:
        run_dir: the run folder.
        resume: continue the run there (``state.json`` must exist), else start one (it must not).
        fresh: the state of a new run.
        what: the run's kind, for messages (``"self-play"``).
        config: the resolved config; with ``resume``, compared with the run's saved ``config.yaml``
            by :func:`~sb3_avt.common.config_io.resume_config` (a change outside ``budget_keys`` and
            ``ignored`` is refused; budget extensions are recorded).
        budget_keys: dotted config keys that a resume may raise (e.g. ``"selfplay.total_interactions"``).
        ignored: dotted keys (or sections) this stage does not use, left out of the comparison.

    Raises:
        ValueError: resume without a run, a run without resume, an unreadable ``state.json``, or a
            changed config, in one line.
    """
    path = run_dir / STATE_FILE
    if resume and not path.exists():
        raise ValueError(
            f"--resume: no {what} checkpoint in {run_dir} ({STATE_FILE} missing); start without --resume"
        )
    if not resume and path.exists():
        raise ValueError(
            f"{run_dir} already holds a {what} run; pass --resume to continue it or choose another run_dir"
        )
    if not resume:
        return {**fresh, RUN_ID_KEY: new_run_id(run_dir)}
    try:
        state = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"--resume: {path} is unreadable ({' '.join(str(e).split())})") from None
    if not isinstance(state, dict):
        raise ValueError(f"--resume: {path} must hold a JSON object, got {type(state).__name__}")
    if config is not None:
        resume_config(run_dir, config, budget_keys, ignored)
    return state


def save_run_checkpoint(
    checkpoints: Zoo, models: dict[str, Any], step: int, state: dict[str, Any], run_dir: Path
) -> None:
    """Save ``models`` at ``step``, then ``state`` naming them, then drop every other step.

    The order keeps one consistent set on disk at every point: until ``state.json`` is replaced, it
    names the previous set, which is still there; afterwards it names the new one. A kill in between
    leaves extra entries (the new step, or the old one), which the next checkpoint drops. ``state``
    gains the key ``"checkpoint"``: the step and each role's file and sha256.
    """
    saved = {
        role: checkpoints.add(role, model, step, metrics={"num_timesteps": int(model.num_timesteps)})
        for role, model in models.items()
    }
    state[CHECKPOINT_KEY] = {
        "step": int(step),
        "files": {role: {"file": e.file, "sha256": e.sha256} for role, e in saved.items()},
    }
    write_atomic(run_dir / STATE_FILE, json.dumps(state, indent=2) + "\n")
    for role in models:
        for old in checkpoints.entries(role):
            if old.step != step:
                checkpoints.remove(role, old.step)


def checkpoint_entry(checkpoints: Zoo, state: dict[str, Any], role: str) -> Entry:
    """The entry of ``role`` in the checkpoint set that ``state`` (a loaded ``state.json``) names.

    A ``state.json`` written before sets were named is accepted only when every role's latest
    checkpoint has one step (with a warning: its counters cannot be checked against them).

    Raises:
        ValueError: in one line, when that entry is missing, differs from the one named, or the
            roles' checkpoints disagree; the run cannot resume consistently.
    """
    where = f"--resume: {checkpoints.root.parent / STATE_FILE}"
    named = state.get(CHECKPOINT_KEY)
    if named is None:
        steps = {r: checkpoints.latest(r).step for r in _roles(checkpoints)}
        if len(set(steps.values())) != 1:
            raise ValueError(
                f"{where} names no checkpoint set and the checkpoints disagree ({_steps(steps)}): an "
                "interrupted checkpoint write; the run cannot resume consistently, start a new run_dir"
            )
        warnings.warn(
            f"{where} names no checkpoint set (an older run); resuming from step "
            f"{next(iter(steps.values()))}",
            UserWarning,
            stacklevel=3,
        )
        return checkpoints.latest(role)
    files = named.get("files") if isinstance(named, dict) else None
    step = named.get("step") if isinstance(named, dict) else None
    if not isinstance(files, dict) or isinstance(step, bool) or not isinstance(step, int):
        raise ValueError(
            f"{where}: {CHECKPOINT_KEY!r} must be {{'step': int, 'files': {{role: ...}}}}, got {named!r}"
        )
    if not isinstance(files.get(role), dict):
        raise ValueError(f"{where} names no {role!r} checkpoint; it names {sorted(files)}")
    listed = [e for e in checkpoints.entries(role) if e.step == step]
    if not listed or listed[0].sha256 != files[role].get("sha256"):
        found = f"it lists {role!r} at steps {[e.step for e in checkpoints.entries(role)]}"
        what = "a different" if listed else "no"
        raise ValueError(
            f"{where} names {role!r} at step {step} ({files[role].get('file')}), but {checkpoints.root} holds "
            f"{what} one ({found}): an interrupted checkpoint write; the run cannot resume consistently"
        )
    return listed[0]


def resume_model(
    checkpoints: Zoo, role: str, env: Any, run_dir: Path, state: dict[str, Any], **kwargs: Any
) -> Any:
    """The run's checkpoint of ``role`` that ``state`` names (:func:`checkpoint_entry`) on ``env``,
    with its timestep count and tensorboard folder; ``kwargs`` go to ``Zoo.load``."""
    entry = checkpoint_entry(checkpoints, state, role)
    model = checkpoints.load(entry, env=env, **kwargs)
    model.num_timesteps = int(entry.metrics.get("num_timesteps", 0))
    model.tensorboard_log = str(Path(run_dir) / "tb")
    return model


def _roles(checkpoints: Zoo) -> list[str]:
    return sorted({e.role for e in checkpoints.entries()})


def _steps(steps: dict[str, int]) -> str:
    return ", ".join(f"{r}@{s}" for r, s in steps.items())
