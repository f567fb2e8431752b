"""Options several stages share that name the game's rules, declared once.

:func:`add_rules_arguments` declares ``--max-steps`` (the episode limit), ``--visibility`` (what
"in view" means) and ``--collision`` (which contacts are penalised), each with the trained rule as
its default; :func:`rules_of` reads them back as the keyword arguments the evaluations take.
(:mod:`sb3_avt.common.cli` holds the options that need no game; these need the env's constants.)
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from sb3_avt.common.cli import positive_int
from sb3_avt.envs.constants import COLLISION_RULES, MAX_STEPS, VISIBILITY_RULES

RULES = ("max_steps", "visibility", "collision")
DEFAULT_RULES = {"max_steps": MAX_STEPS, "visibility": "rays", "collision": "contact"}


def add_rules_arguments(parser: argparse.ArgumentParser, rules: Sequence[str] = RULES) -> None:
    """Declare the options of ``rules`` (a subset of :data:`RULES`) on ``parser``."""
    unknown = sorted(set(rules) - set(RULES))
    if unknown:
        raise ValueError(f"rules {unknown}: valid: {list(RULES)}")
    if "max_steps" in rules:
        parser.add_argument(
            "--max-steps",
            type=positive_int,
            default=MAX_STEPS,
            help=f"episode limit (default: {MAX_STEPS}, the paper's)",
        )
    if "visibility" in rules:
        parser.add_argument(
            "--visibility",
            choices=VISIBILITY_RULES,
            default=DEFAULT_RULES["visibility"],
            help="what 'in view' means: rays (default, as trained), pixels (what the image shows) or "
            "cone (the SPEC's: cone and range, occlusion ignored)",
        )
    if "collision" in rules:
        parser.add_argument(
            "--collision",
            choices=COLLISION_RULES,
            default=DEFAULT_RULES["collision"],
            help="which contacts are penalised: contact (default, any, as trained) or players "
            "(others' bodies only)",
        )


def rules_of(args: argparse.Namespace) -> dict[str, Any]:
    """The rules ``args`` holds, as ``{"max_steps": ..., "visibility": ..., "collision": ...}``."""
    return {k: getattr(args, k) for k in RULES if hasattr(args, k)}


__all__ = ["DEFAULT_RULES", "RULES", "add_rules_arguments", "rules_of"]
