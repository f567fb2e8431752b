"""Evaluation: the experiments built on :mod:`sb3_avt.measure` (the paper's columns, the meta
stage's tables and curriculum, batched games, videos of failures, trackers by name, Ray tasks).
The per-episode metrics, the settings runner and the results files are re-exported here with the
privileged follower; tables and reports of the numbers are :mod:`sb3_avt.reporting`.

Example:
    >>> from sb3_avt.evaluation import PrivilegedFollower, evaluate_settings
    >>> from sb3_avt.reporting import print_table
    >>> results = evaluate_settings(PrivilegedFollower(), ["nav-0", "nav-4"], n_episodes=100)  # doctest: +SKIP
    >>> print_table(results)  # doctest: +SKIP
"""

from sb3_avt import measure as _measure
from sb3_avt.baselines.follower import FollowerConfig, PrivilegedFollower
from sb3_avt.measure import *  # noqa: F403 - the metrics and the runner, as before they were a layer of their own
from sb3_avt.measure.results import load_results, save_results

__all__ = ["FollowerConfig", "PrivilegedFollower", "load_results", "save_results"]
__all__ += _measure.__all__
