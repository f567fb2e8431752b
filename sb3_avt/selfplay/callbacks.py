"""Small SB3 callbacks with one job each, composed per learning phase by :func:`phase_callbacks`.

The trainers (self-play, fine-tuning, the visual RL baselines, adversarial testing) call
``model.learn`` once per phase with an open-ended ``total_timesteps`` and stop it from a callback,
because a phase's budget is counted in game steps of the whole run (which a resume continues), not in
one ``learn`` call's timesteps. Each job is its own callback, as in SB3's
``stable_baselines3.common.callbacks`` (``StopTrainingOnMaxEpisodes`` and friends), and SB3's
``CallbackList`` runs them: every callback's ``on_step`` is called each step and training goes on
only while all of them return True.

Example:
    >>> from stable_baselines3.common.callbacks import CallbackList
    >>> callback = CallbackList([CountSteps(print), StopAfterSteps(1000)])  # doctest: +SKIP
    >>> model.learn(10**12, callback=callback)  # doctest: +SKIP
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from tqdm.auto import tqdm

from sb3_avt.common.sb3_logging import attach
from sb3_avt.selfplay.vec_env import SelfPlayVecEnv

# (a RaySelfPlayVecEnv has the same num_games and episode_stats: sb3_avt.selfplay.ray_vec_env)

__all__ = [
    "CountSteps",
    "LogEpisodeStats",
    "LogToCallable",
    "ProgressBar",
    "StopAfterSeconds",
    "StopAfterSteps",
    "phase_callbacks",
]


class _PerStep(BaseCallback):
    """A callback that counts ``per_step`` game steps for every vectorised step of ``learn``.

    ``per_step=None`` counts the VecEnv's ``num_envs``. A self-play VecEnv passes its number of games:
    where target and distractors share one learner, each game has several slots (envs of the VecEnv),
    and one vectorised step is one step of every game, not of every slot.
    """

    def __init__(self, per_step: int | None = None) -> None:
        super().__init__()
        self.per_step = per_step

    def _steps(self) -> int:
        if self.per_step is not None:
            return self.per_step
        return self.training_env.num_envs if self.training_env is not None else 1


class CountSteps(_PerStep):
    """Calls ``on_steps(n)`` after every vectorised step, ``n`` the game steps it took."""

    def __init__(self, on_steps: Callable[[int], None], per_step: int | None = None) -> None:
        super().__init__(per_step)
        self.on_steps = on_steps

    def _on_step(self) -> bool:
        self.on_steps(self._steps())
        return True


class StopAfterSteps(_PerStep):
    """Stops ``learn`` once ``budget`` game steps (summed over the games) were taken in it.

    ``budget <= 0`` stops after the first step; SB3 always takes one before asking.
    """

    def __init__(self, budget: int, per_step: int | None = None) -> None:
        super().__init__(per_step)
        self.budget = budget
        self.done = 0

    def _on_step(self) -> bool:
        self.done += self._steps()
        return self.done < self.budget


class StopAfterSeconds(BaseCallback):
    """Stops ``learn`` once ``seconds`` of ``clock`` have passed since training started.

    Args:
        seconds: the time left to this call (a run that spans resumes passes what its budget has left).
        clock: seconds as a float, ``time.monotonic`` by default; a test passes a fake one.
    """

    def __init__(self, seconds: float, clock: Callable[[], float] = time.monotonic) -> None:
        super().__init__()
        self.seconds = seconds
        self.clock = clock
        self.start = 0.0

    def _on_training_start(self) -> None:
        self.start = self.clock()

    def _on_step(self) -> bool:
        return self.clock() - self.start < self.seconds


class ProgressBar(_PerStep):
    """Advances a tqdm bar owned by the caller (one bar across phases, unlike SB3's own, per ``learn``)."""

    def __init__(self, bar: tqdm, per_step: int | None = None) -> None:
        super().__init__(per_step)
        self.bar = bar

    def _on_step(self) -> bool:
        self.bar.update(self._steps())
        return True


class LogToCallable(BaseCallback):
    """Forwards SB3's logger records to ``log`` (e.g. wandb's) under ``prefix`` (see ``sb3_logging``)."""

    def __init__(self, log: Callable[[dict], None], prefix: str = "") -> None:
        super().__init__()
        self.log = log
        self.prefix = prefix

    def _on_training_start(self) -> None:
        attach(self.logger, self.log, self.prefix)

    def _on_step(self) -> bool:
        return True


class LogEpisodeStats(BaseCallback):
    """Records the mean of the self-play games' recent episode figures at the end of every rollout."""

    KEYS = ("tracker_return", "length", "success", "distractors_in_view")

    def __init__(self, env: SelfPlayVecEnv) -> None:
        super().__init__()
        self.env = env

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        stats = list(self.env.episode_stats)
        if stats:
            for key in self.KEYS:
                self.logger.record(f"selfplay/{key}", float(np.mean([s[key] for s in stats])))


def phase_callbacks(
    env: SelfPlayVecEnv,
    budget: int,
    on_interactions: Callable[[int], None],
    bar: tqdm | None = None,
    log: Callable[[dict], None] | None = None,
    prefix: str = "",
    seconds: float | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> CallbackList:
    """The callbacks of one learning phase: count, stop at ``budget`` game steps (or after ``seconds``
    of ``clock``), advance ``bar``, forward the logger to ``log``, record the games' episode figures."""
    games = env.num_games
    callbacks: list[BaseCallback] = [CountSteps(on_interactions, games), StopAfterSteps(budget, games)]
    if seconds is not None:
        callbacks.append(StopAfterSeconds(seconds, clock))
    if bar is not None:
        callbacks.append(ProgressBar(bar, games))
    if log is not None:
        callbacks.append(LogToCallable(log, prefix))
    callbacks.append(LogEpisodeStats(env))
    return CallbackList(callbacks)
