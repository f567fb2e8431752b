"""Shared pieces of the stage entry points: preset and override arguments, wandb set-up."""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from typing import Any


def add_config_arguments(parser: argparse.ArgumentParser, default_preset: str = "quick") -> None:
    parser.add_argument(
        "--preset",
        default=default_preset,
        help="'quick' (minutes), 'paper' (the SPEC's budget) or a path to a YAML config",
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config entry, e.g. --set selfplay.num_games=4 (repeatable)",
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue the run in run_dir from its last checkpoint"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def start_wandb(
    mode: str, project: str, run_dir: str, config: dict[str, Any]
) -> tuple[Callable[[dict], None] | None, Any]:
    """A ``log`` function and the run, with wandb offline by default (``mode="online"`` to sync).

    Returns ``(None, None)`` when ``mode == "disabled"``.
    """
    if mode == "disabled":
        return None, None
    import wandb

    os.makedirs(run_dir, exist_ok=True)
    run = wandb.init(project=project, dir=run_dir, mode=mode, config=config, reinit="finish_previous")
    return run.log, run
