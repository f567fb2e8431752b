"""Self-play: the alternating learners on top of the checkpoint pool (:mod:`sb3_avt.pool`, re-exported here)."""

from sb3_avt.pool import (
    DEFAULT_P_LATEST,
    STRATEGIES,
    Entry,
    Zoo,
    ZooError,
    register_algorithm,
    register_class,
    space_from_json,
    space_to_json,
)

__all__ = [
    "DEFAULT_P_LATEST",
    "STRATEGIES",
    "Entry",
    "Zoo",
    "ZooError",
    "register_algorithm",
    "register_class",
    "space_from_json",
    "space_to_json",
]
