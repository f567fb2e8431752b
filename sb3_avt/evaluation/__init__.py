"""Evaluation: experiments and reports on top of :mod:`sb3_avt.measure` (per-episode metrics and
the settings runner, re-exported here with the privileged follower).

Example:
    >>> from sb3_avt.evaluation import PrivilegedFollower, evaluate_settings, print_table
    >>> results = evaluate_settings(PrivilegedFollower(), ["nav-0", "nav-4"], n_episodes=100)  # doctest: +SKIP
    >>> print_table(results)  # doctest: +SKIP
"""

from sb3_avt import measure as _measure
from sb3_avt.evaluation.report import format_table, load_results, markdown_table, print_table, save_results
from sb3_avt.measure import *  # noqa: F403 - the metrics and the runner, as before they were a layer of their own
from sb3_avt.policies.follower import FollowerConfig, PrivilegedFollower

__all__ = [
    "FollowerConfig",
    "PrivilegedFollower",
    "format_table",
    "load_results",
    "markdown_table",
    "print_table",
    "save_results",
]
__all__ += _measure.__all__
