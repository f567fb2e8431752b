"""SB3's logger records (losses, entropy, ``rollout/ep_rew_mean``, ...) forwarded to wandb.

SB3 writes its records to the output formats of ``model.logger`` (stdout, csv, tensorboard); it
has no wandb format, and wandb's own SB3 callback lives in the ``wandb`` package and logs through
tensorboard syncing. :class:`LogOutputFormat` is an SB3 ``KVWriter`` that hands every numeric
record to a ``log`` callable (``wandb.Run.log``), keys prefixed with the role, so each stage's
wandb run holds the same scalars as its tensorboard files. SB3 rebuilds the logger at every
``learn`` call, so :func:`attach` is called from a callback's ``_on_training_start``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from stable_baselines3.common.logger import KVWriter, Logger


class LogOutputFormat(KVWriter):
    """An SB3 output format that calls ``log({prefix + key: value, ...})`` at every dump.

    Records excluded from ``"wandb"`` (SB3's ``exclude`` argument) and non-numeric ones (videos,
    figures, text) are left out; ``prefix + "step"`` carries SB3's step (``num_timesteps``).
    """

    def __init__(self, log: Callable[[dict[str, Any]], Any], prefix: str = "") -> None:
        self.log = log
        self.prefix = prefix

    def write(
        self, key_values: dict[str, Any], key_excluded: dict[str, tuple[str, ...]], step: int = 0
    ) -> None:
        data = {}
        for key, value in key_values.items():
            excluded = key_excluded.get(key) or ()
            if "wandb" in excluded or isinstance(value, bool):
                continue
            if isinstance(value, int | float | np.integer | np.floating):
                data[f"{self.prefix}{key}"] = float(value)
        if data:
            self.log({**data, f"{self.prefix}step": int(step)})

    def close(self) -> None:
        pass


def attach(logger: Logger, log: Callable[[dict[str, Any]], Any] | None, prefix: str = "") -> None:
    """Add a :class:`LogOutputFormat` of ``log`` to ``logger`` (once per prefix); no-op without ``log``."""
    if log is None:
        return
    if not any(isinstance(f, LogOutputFormat) and f.prefix == prefix for f in logger.output_formats):
        logger.output_formats.append(LogOutputFormat(log, prefix))
