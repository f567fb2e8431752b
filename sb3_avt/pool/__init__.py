"""The checkpoint pool ("zoo"): every role's snapshots in one folder, with a manifest.

A layer of its own, below self-play, distillation and evaluation, which all read from it: the
manifest and its entries (:mod:`~sb3_avt.pool.zoo`), the file format that rebuilds a network
from plain JSON and an allow-list (:mod:`~sb3_avt.pool.zoo_format`), and the checks that a file
from a stranger is data (:mod:`~sb3_avt.pool.untrusted`); the pools shipped in the package
(:mod:`~sb3_avt.pool.shipped`: :func:`open_pool` opens ``zoo/meta`` from a clone or an installed
wheel).
"""

from sb3_avt.pool.shipped import open_pool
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
    "open_pool",
    "register_algorithm",
    "register_class",
    "space_from_json",
    "space_to_json",
]
