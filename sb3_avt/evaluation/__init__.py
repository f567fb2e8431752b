"""Evaluation: per-episode metrics, the settings runner, the privileged follower and result tables.

Example:
    >>> from sb3_avt.evaluation import PrivilegedFollower, evaluate_settings, print_table
    >>> results = evaluate_settings(PrivilegedFollower(), ["nav-0", "nav-4"], n_episodes=100)  # doctest: +SKIP
    >>> print_table(results)  # doctest: +SKIP
"""

from sb3_avt.evaluation.report import format_table, load_results, markdown_table, print_table, save_results
from sb3_avt.measure.metrics import EpisodeAccumulator, EpisodeRecord, record_episode, summarise
from sb3_avt.measure.runner import (
    EvaluationResult,
    Setting,
    as_actor,
    evaluate,
    evaluate_settings,
    replay_episode,
)
from sb3_avt.policies.follower import FollowerConfig, PrivilegedFollower

__all__ = [
    "EpisodeAccumulator",
    "EpisodeRecord",
    "EvaluationResult",
    "FollowerConfig",
    "PrivilegedFollower",
    "Setting",
    "as_actor",
    "evaluate",
    "evaluate_settings",
    "format_table",
    "load_results",
    "markdown_table",
    "print_table",
    "record_episode",
    "replay_episode",
    "save_results",
    "summarise",
]
