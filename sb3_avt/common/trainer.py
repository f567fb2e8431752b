"""The start every stage trainer shares: its config, progress and log, torch threads, and its run
folder's resumable state (the model: SB3's ``BaseAlgorithm``, which holds what all algorithms need
so that each subclass writes only what is its own).

:class:`StageTrainer` opens the run (``state.json``: a fresh run or exactly the checkpoint a resume
names, see :mod:`sb3_avt.common.run_state`) and gives the run its id; a subclass checks its own
inputs first (nothing is written before they pass), calls ``super().__init__``, then builds its
games and models. Every trainer is a context manager that closes them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from sb3_avt.common.run_state import open_run_state, run_id
from sb3_avt.common.torch_setup import configure_torch


class StageTrainer:
    """Config, progress, log, threads and the run's state, for the stage trainers.

    Args:
        config: the stage's resolved config (compared with the run's own on resume).
        run_dir: the run folder (``state.json``, ``config.yaml``, checkpoints, logs).
        resume: continue the run in ``run_dir`` (``ValueError`` if there is none).
        progress: show progress bars.
        log: called with a dict of figures as the run goes (e.g. wandb's ``log``).
        fresh: the counters of a fresh run's state.
        what: what the run is, for messages ("self-play", "distillation", ...).
        budget_keys: config keys a resume may raise (the budgets).
        ignored: config keys a resume may change freely.

    Attributes:
        state: the run's state (counters, ``run_id``, the checkpoint it names).
        run_id: the run's id, written into every pool entry it adds.
    """

    def __init__(
        self,
        config: Any,
        run_dir: str | Path,
        resume: bool,
        progress: bool,
        log: Callable[[dict], None] | None,
        *,
        fresh: dict[str, Any],
        what: str,
        budget_keys: Sequence[str],
        ignored: Sequence[str] = ("wandb",),
    ) -> None:
        self.config = config
        self.progress = progress
        self.log = log
        configure_torch(config.threads)  # every stage's config has its process's torch threads
        self.run_dir = Path(run_dir)
        self.state = open_run_state(
            self.run_dir,
            resume,
            fresh,
            what,
            config=config,
            budget_keys=tuple(budget_keys),
            ignored=tuple(ignored),
        )
        self.run_id = run_id(self.state)

    def close(self) -> None:
        """Release the games, processes and writers the trainer holds (subclasses add theirs)."""

    def __enter__(self) -> StageTrainer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = ["StageTrainer"]
