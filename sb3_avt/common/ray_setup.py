"""Ray, the optional engine for work beyond one process: importing it and joining or starting it.

``ray`` is an optional dependency (``pip install 'sb3_avt[ray]'``); the callers (the DAgger
samplers' ``sampler.backend=ray``, ``evaluate_tracker --backend ray``) import it through
:func:`import_ray`, which says how to install it, and start it with :func:`start_ray`.
"""

from __future__ import annotations

from typing import Any

INSTALL = "pip install 'sb3_avt[ray]' (or pip install ray)"


def import_ray(what: str = "the Ray backend") -> Any:
    """The ``ray`` module, or ``ImportError`` saying that ``what`` needs it and how to install it."""
    try:
        import ray
    except ImportError:
        raise ImportError(f"{what} needs Ray: {INSTALL}") from None
    return ray


def start_ray(ray: Any, address: str | None) -> bool:
    """Join the cluster at ``address`` (``None``: Ray's ``RAY_ADDRESS``, else a new local instance)
    unless Ray is already initialised; returns whether this call started it (then the caller shuts
    it down when done)."""
    if ray.is_initialized():
        return False
    ray.init(address=address, include_dashboard=False, log_to_driver=False, configure_logging=False)
    return True
