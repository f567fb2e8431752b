"""Validators shared by the typed configs: one line naming the bad value and what is valid."""

from __future__ import annotations

from typing import Any

__all__ = ["is_positive_int", "require_positive_ints"]


def is_positive_int(value: Any) -> bool:
    """Whether ``value`` is an int >= 1 (``True`` is not: YAML's ``yes`` must not pass as 1)."""
    return not isinstance(value, bool) and isinstance(value, int) and value >= 1


def require_positive_ints(obj: Any, *names: str, where: str = "") -> None:
    """``ValueError`` for the first attribute of ``names`` on ``obj`` that is not a positive int,
    named ``<where>.<name>`` (or ``<name>``)."""
    for name in names:
        value = getattr(obj, name)
        if not is_positive_int(value):
            label = f"{where}.{name}" if where else name
            raise ValueError(f"{label}={value!r} invalid; valid: a positive int")
