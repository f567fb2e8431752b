"""Shared pieces of the stage entry points: preset and override arguments, wandb set-up, the command line."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from collections.abc import Callable, Sequence
from typing import Any


def add_config_arguments(
    parser: argparse.ArgumentParser, default_preset: str = "quick", resume: bool = True
) -> None:
    """``--preset``, ``--set KEY=VALUE`` (into ``overrides``), ``--no-progress`` and, if ``resume``, ``--resume``."""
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
    if resume:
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


def run_stage(doc: str, project: str, make: Callable[..., Any], argv: list[str] | None = None) -> Any:
    """Parse a stage's arguments, build its runner with ``make(config, resume=, progress=, log=)``,
    run it with wandb around it, and close it whatever happens; returns what ``run()`` returned."""
    from sb3_avt.common.config_io import to_dict
    from sb3_avt.selfplay.config import MetaConfig

    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_arguments(parser)
    args = parser.parse_args(argv)
    config = MetaConfig.from_preset(args.preset, args.overrides)
    log, run = start_wandb(config.wandb, project, config.run_dir, to_dict(config))
    runner = make(config, resume=args.resume, progress=not args.no_progress, log=log)
    return config, run_and_close(runner, run)


def run_and_close(runner: Any, run: Any = None) -> Any:
    """``runner.run()``, then close the runner and finish the wandb ``run`` whatever happens."""
    try:
        return runner.run()
    finally:
        runner.close()
        if run is not None:
            run.finish()


def command_line(module: str, argv: Sequence[str] | None = None) -> str:
    """``python -m <module> <args>`` as a shell would take it back (arguments with spaces quoted).

    ``argv``: the arguments (``None``: this process's ``sys.argv[1:]``).
    """
    args = list(sys.argv[1:] if argv is None else argv)
    return " ".join(["python", "-m", module, *(shlex.quote(a) for a in args)])
