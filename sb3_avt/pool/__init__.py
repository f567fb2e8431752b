"""The checkpoint pool ("zoo"): every role's snapshots in one folder, with a manifest.

A layer of its own, below self-play, distillation and evaluation, which all read from it: the
manifest and its entries (:mod:`~sb3_avt.pool.zoo`), the file format that rebuilds a network
from plain JSON and an allow-list (:mod:`~sb3_avt.pool.zoo_format`), and the checks that a file
from a stranger is data (:mod:`~sb3_avt.pool.untrusted`).
"""

from sb3_avt.pool.zoo import (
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
