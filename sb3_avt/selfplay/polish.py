"""The meta tracker's whole fine-tuning: the first fine-tuning, then the second (``finetune.polish``).

Issue 14's teacher is the paper preset's fine-tuned tracker fine-tuned once more at a lower learning
rate without the entropy bonus; :class:`MetaTrackerFinetune` runs both in one invocation of
``python -m sb3_avt.finetune_tracker``. Each phase is a :class:`~sb3_avt.selfplay.trainer.TrackerFinetuner`
run with its own folder (``run_dir/finetune``, then ``run_dir/polish``), state, checkpoint and run id,
and each adds its tracker to the pool as a meta tracker, so the first phase's result stays there
beside the second's (the pool's latest meta tracker, the teacher, is the second's).

``resume=True`` resumes the first phase (a finished one only adds its tracker again: the same
parameters at the same step) and then resumes the second where ``run_dir/polish`` holds its state,
else starts it; the second phase's config is the first's with the polish's budget, learning rate and
entropy bonus (:meth:`~sb3_avt.selfplay.config.MetaConfig.polish_config`), so a resume that changes
the first phase's config is refused by either phase.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from sb3_avt.common.run_state import STATE_FILE
from sb3_avt.pool.zoo import Entry
from sb3_avt.selfplay.config import MetaConfig
from sb3_avt.selfplay.trainer import TrackerFinetuner

POLISH_FOLDER = "polish"


class MetaTrackerFinetune:
    """The first fine-tuning, then ``finetune.polish`` if it has interactions; ``run()`` returns the
    pool entry of the last phase's meta tracker.

    Args:
        config: the resolved :class:`MetaConfig`.
        resume: continue the run in ``run_dir`` (``ValueError`` if there is none).
        progress: show progress bars.
        log: called with a dict of figures as the run goes (e.g. wandb's ``log``).

    Attributes:
        state: the running phase's state (the first phase's until it ends: its run id names the run).
        run_dir: the running phase's folder (where a Ctrl-C checkpoint goes).
    """

    def __init__(
        self,
        config: MetaConfig,
        resume: bool = False,
        progress: bool = True,
        log: Callable[[dict], None] | None = None,
    ) -> None:
        polish_state = Path(config.run_dir) / POLISH_FOLDER / STATE_FILE
        if not resume and polish_state.exists():
            # refused now, not after the first phase's hours
            raise ValueError(
                f"{polish_state.parent} already holds a second fine-tuning run; pass --resume to continue "
                "it or choose another run_dir"
            )
        self.config = config
        self.resume = resume
        self.progress = progress
        self._log = log
        self._polish_state = polish_state
        self.phase: TrackerFinetuner | None = TrackerFinetuner(config, resume, progress, log)

    @property
    def log(self) -> Callable[[dict], None] | None:
        return self._log

    @log.setter
    def log(self, log: Callable[[dict], None] | None) -> None:
        self._log = log
        if self.phase is not None:
            self.phase.log = log

    @property
    def state(self) -> dict[str, Any]:
        return self.phase.state if self.phase is not None else {}

    @property
    def run_dir(self) -> Path | None:
        return self.phase.run_dir if self.phase is not None else None

    def run(self) -> Entry:
        """Both phases (or the first alone); the pool entry of the last one's meta tracker."""
        assert self.phase is not None, "run() after close()"
        entry = self.phase.run()
        if self.config.finetune.polish.interactions == 0:
            return entry
        self.close()
        second = self.config.polish_config(entry.step)
        resume = self.resume and self._polish_state.exists()
        self.phase = TrackerFinetuner(second, resume, self.progress, self._log, folder=POLISH_FOLDER)
        return self.phase.run()

    def checkpoint(self) -> None:
        """Save the running phase's checkpoint now, so ``resume=True`` continues from here (Ctrl-C)."""
        if self.phase is not None:
            self.phase.checkpoint()

    def close(self) -> None:
        if self.phase is not None:
            self.phase.close()
            self.phase = None

    def __enter__(self) -> MetaTrackerFinetune:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = ["POLISH_FOLDER", "MetaTrackerFinetune"]
