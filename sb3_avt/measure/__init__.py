"""Measuring trackers: per-episode metrics (AR, EL, SR, mislead versus lost) and the settings runner.

This layer sits just above the environments: it needs nothing but actors and the game, so the
training stages (self-play's episode statistics, distillation's in-run evaluation, the baselines'
tuner) use it without reaching up into :mod:`sb3_avt.evaluation`, which builds experiments and
reports on top of it.

Example:
    >>> from sb3_avt.measure import Setting, evaluate
    >>> Setting.parse("nav-4")
    Setting(kind='nav', num_distractors=4)
"""

from sb3_avt.measure.metrics import EpisodeAccumulator, EpisodeRecord, record_episode, summarise
from sb3_avt.measure.runner import (
    EvaluationResult,
    Setting,
    as_actor,
    evaluate,
    evaluate_settings,
    replay_episode,
)

__all__ = [
    "EpisodeAccumulator",
    "EpisodeRecord",
    "EvaluationResult",
    "Setting",
    "as_actor",
    "evaluate",
    "evaluate_settings",
    "record_episode",
    "replay_episode",
    "summarise",
]
