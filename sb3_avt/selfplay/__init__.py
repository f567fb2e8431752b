"""Self-play: the model pool of every role's snapshots ("zoo") and, on top of it, the alternating learners."""

from sb3_avt.selfplay.zoo import (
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
