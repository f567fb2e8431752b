"""Self-play: the alternating learners on top of the checkpoint pool (:mod:`sb3_avt.pool`, re-exported here)."""

from sb3_avt import pool as _pool
from sb3_avt.pool import *  # noqa: F403 - the pool's public names, as before it was a package of its own

__all__ = list(_pool.__all__)
