"""Shared pieces of the stage entry points: preset and override arguments, checked numbers, wandb
set-up, the run with its Ctrl-C checkpoint, and the command line.

Every entry point turns a bad value into one ``parser.error`` line (exit status 2) before any work
starts: :func:`load_config` for a preset with ``--set`` overrides, :func:`positive_int` and
:func:`int_in` as argparse types for plain numbers.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import shlex
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn, TypeVar

import yaml

from sb3_avt.common.validate import require_writable, require_writable_file

T = TypeVar("T")

#: Largest ``--seed``: numpy and gymnasium seeds are 32-bit unsigned ints.
MAX_SEED = 2**32 - 1

#: Exit status of a run stopped by Ctrl-C (128 + SIGINT, what a shell reports).
INTERRUPTED = 130


def add_config_arguments(
    parser: argparse.ArgumentParser,
    default_preset: str = "quick",
    resume: bool = True,
    progress: bool = True,
    example: str = "selfplay.num_games=4",
    print_config: bool = True,
) -> None:
    """``--preset``, ``--set KEY=VALUE`` (into ``overrides``) and, if asked, ``--resume``,
    ``--no-progress`` and ``--print-config``; ``example`` is a valid ``--set`` of this entry point."""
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
        help=f"override a config entry, e.g. --set {example} (repeatable)",
    )
    if resume:
        parser.add_argument(
            "--resume", action="store_true", help="continue the run in run_dir from its last checkpoint"
        )
    if progress:
        parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    if print_config:
        parser.add_argument(
            "--print-config",
            action="store_true",
            help="print the resolved config (the preset with every --set) as YAML and exit",
        )


def add_evaluation_arguments(
    parser: argparse.ArgumentParser,
    out: Path | None,
    episodes: int = 100,
    out_help: str = "output folder",
    out_type: Callable[[str], Path] | None = None,
) -> None:
    """The options every evaluation entry point shares, declared once: ``--episodes`` (a positive
    int), ``--seed`` (episode ``i`` uses env seed ``seed + i``), ``--out`` (default ``out``;
    ``None``: no default; a folder, checked by :func:`output_folder`, unless ``out_type`` says
    otherwise, e.g. :func:`output_file`) and ``--no-progress``."""
    parser.add_argument(
        "--episodes", type=positive_int, default=episodes, help=f"episodes per setting (default: {episodes})"
    )
    parser.add_argument(
        "--seed", type=int_in(0, MAX_SEED), default=0, help="episode i uses env seed seed + i (default: 0)"
    )
    default = "" if out is None else f" (default: {out.as_posix()})"
    parser.add_argument("--out", type=out_type or output_folder, default=out, help=out_help + default)
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def stage_parser(module: str, description: str | None) -> argparse.ArgumentParser:
    """The parser of the stage ``python -m <module>``: its ``prog`` names the module and its
    ``--help`` shows ``description`` (the entry point's docstring, examples included) as written."""
    return argparse.ArgumentParser(
        prog=f"python -m {module}",
        description=description,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def add_backend_arguments(parser: argparse.ArgumentParser, jobs: str) -> None:
    """``--backend local|ray`` and ``--ray-address``, declared once for the stages whose ``jobs``
    (e.g. "columns", "seeds") can run as Ray tasks."""
    parser.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help=f"local: the {jobs} one after another in this process; ray: each a Ray task "
        "(pip install 'sb3_avt[ray]'), the files written here as they finish",
    )
    parser.add_argument(
        "--ray-address", help="the Ray cluster to join with --backend ray (default: RAY_ADDRESS, else local)"
    )


def positive_int(text: str) -> int:
    """An argparse ``type``: an int ``>= 1`` (``--threads``, ``--episodes``, ``--max-steps``)."""
    return int_in(1, None)(text)


def int_in(low: int, high: int | None = None) -> Callable[[str], int]:
    """An argparse ``type``: an int in ``low..high`` (``high=None``: no upper bound)."""
    if high is not None:
        valid = f"an int in {low}..{high}"
    else:
        valid = "a positive int" if low == 1 else f"an int >= {low}"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} invalid; valid: {valid}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{text!r} invalid; valid: {valid}")
        return value

    return parse


def _checked_path(check: Callable[[str, str], object], text: str) -> Path:
    """``text`` as a path once ``check(text, "--out")`` passed; its ``ValueError`` as argparse's."""
    try:
        check(text, "--out")
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return Path(text)


def output_folder(text: str) -> Path:
    """An argparse ``type``: a folder that exists and is writable, or can be made (checked before
    any evaluation runs, so its results are never lost to a bad ``--out``)."""
    return _checked_path(require_writable, text)


def output_file(text: str) -> Path:
    """An argparse ``type``: a file that can be (re)written, in a folder that exists or can be made
    (checked before any work, as :func:`output_folder`)."""
    return _checked_path(require_writable_file, text)


def _one_line(error: BaseException) -> str:
    """An exception's message on one line (YAML's span several)."""
    return " ".join(str(error).split())


def load_config(
    parser: argparse.ArgumentParser,
    from_preset: Callable[[str, list[str]], T],
    preset: str,
    overrides: Sequence[str],
    print_config: bool = False,
) -> T:
    """``from_preset(preset, overrides)``, or ``parser.error`` (exit 2) naming the bad value.

    With ``print_config`` the resolved config is printed as YAML and the process exits 0.

    Catches what a user's preset or ``--set`` can cause: a value that is not YAML, an unknown key,
    a value of the wrong type or out of range (``ValueError``, ``TypeError``, ``yaml.YAMLError``).
    """
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep:
            continue  # the config's own message says what an override looks like
        try:
            yaml.safe_load(raw)
        except yaml.YAMLError as e:
            problem = getattr(e, "problem", None) or _one_line(e)
            parser.error(
                f"--set {item}: {raw!r} is not a YAML value ({problem}); valid: e.g. {key}=3, "
                f"{key}=0.5, {key}=true, {key}=text, {key}='[a, b]'"
            )
    try:
        config = from_preset(preset, list(overrides))
    except (ValueError, TypeError, yaml.YAMLError) as e:
        parser.error(_one_line(e))
    if print_config:
        from sb3_avt.common.config_io import to_dict

        print(yaml.safe_dump(to_dict(config), sort_keys=False), end="")
        raise SystemExit(0)
    return config


def start_wandb(
    mode: str, project: str, run_dir: str, config: dict[str, Any], run_id: str | None = None
) -> tuple[Callable[[dict], None] | None, Any]:
    """A ``log`` function and the run, with wandb offline by default (``mode="online"`` to sync).

    ``run_id``: the stage's run id (``state.json``'s ``run_id``); the wandb run takes it as its id
    with ``resume="allow"``, so a ``--resume`` continues the same wandb run (offline runs of one
    id are merged by ``wandb sync``). Returns ``(None, None)`` when ``mode == "disabled"``.
    """
    if mode == "disabled":
        return None, None
    import wandb

    os.makedirs(run_dir, exist_ok=True)
    same_run = {"id": wandb_id(run_id), "resume": "allow"} if run_id else {}
    run = wandb.init(
        project=project, dir=run_dir, mode=mode, config=config, reinit="finish_previous", **same_run
    )
    return run.log, run


def wandb_id(run_id: str) -> str:
    """``run_id`` as a wandb run id (letters, digits, ``-`` and ``_``; at most 64 characters)."""
    return re.sub(r"[^A-Za-z0-9_-]", "-", run_id)[-64:]


@dataclass(frozen=True)
class StageRun:
    """What :func:`run_stage` gives back: the resolved config, what ``run()`` returned, the runner."""

    config: Any
    result: Any
    runner: Any


def run_stage(
    doc: str,
    project: str,
    make: Callable[..., Any],
    argv: list[str] | None = None,
    *,
    module: str,
    config_cls: Any,
    example: str = "selfplay.num_games=4",
    options: Callable[[argparse.ArgumentParser], None] | None = None,
    overrides: Callable[[argparse.Namespace], list[str]] | None = None,
    errors: tuple[type[BaseException], ...] = (ValueError,),
    run_dir: Callable[[Any], Any] | None = None,
) -> StageRun:
    """Parse a training stage's arguments, build its runner with ``make(config, resume=, progress=)``,
    run it with wandb around it, and close it whatever happens.

    Args:
        doc: the entry point's docstring (its ``--help``).
        project: the wandb project.
        make: builds the runner from the resolved config.
        argv: the arguments (``None``: the process's).
        module: the entry point (``prog``, and the command that resumes).
        config_cls: the stage's config class (its ``from_preset`` reads ``--preset`` and ``--set``).
        example: a ``--set`` example for ``--help``.
        options: declares the stage's own options beside the shared ones.
        overrides: the ``--set`` items those options stand for (e.g. ``--method sarl`` ->
            ``method=sarl``), applied after the command line's.
        errors: what ``make`` raises for bad input (one ``parser.error`` line, exit 2).
        run_dir: the run folder of a config for wandb (default: ``config.run_dir``).

    A bad config or an ``errors`` of ``make`` (no pool, ``--resume`` without a run) is one
    ``parser.error`` line; Ctrl-C or SIGTERM checkpoints and prints the command that resumes
    (:func:`run_and_close`).
    """
    from sb3_avt.common.config_io import to_dict

    parser = stage_parser(module, doc)
    add_config_arguments(parser, example=example)
    if options is not None:
        options(parser)
    args = parser.parse_args(argv)
    items = list(args.overrides) + (overrides(args) if overrides is not None else [])
    config = load_config(parser, config_cls.from_preset, args.preset, items, args.print_config)
    try:
        runner = make(config, resume=args.resume, progress=not args.no_progress)
    except errors as e:  # ZooError is a ValueError
        parser.error(_one_line(e))
    log, run = start_wandb(
        config.wandb,
        project,
        str(run_dir(config) if run_dir is not None else config.run_dir),
        to_dict(config),
        run_id=getattr(runner, "state", {}).get("run_id"),
    )
    runner.log = log
    return StageRun(config, run_and_close(runner, run, resume_command(module, argv)), runner)


def run_and_close(runner: Any, run: Any = None, resume_with: str | None = None) -> Any:
    """``runner.run()``, then close the runner and finish the wandb ``run`` whatever happens.

    On Ctrl-C (``KeyboardInterrupt``), SIGINT or SIGTERM it first saves the runner's checkpoint, then prints one line
    with ``resume_with`` (the command that continues the run, see :func:`resume_command`) on stderr and
    exits with status 130, without a traceback. The checkpoint is the runner's ``checkpoint()``
    method (every trainer has one).
    """
    try:
        with _stop_signals_interrupt():
            return runner.run()
    except KeyboardInterrupt:
        _exit_interrupted(runner, resume_with)
    finally:
        runner.close()
        if run is not None:
            run.finish()


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


@contextlib.contextmanager
def _stop_signals_interrupt() -> Iterator[None]:
    """SIGTERM (a scheduler's or ``kill``'s stop) interrupts a run as Ctrl-C does, so it checkpoints
    too; and SIGINT does even where the shell started the run in the background with SIGINT ignored
    (``nohup cmd &`` in a script), which would otherwise leave Ctrl-C and ``kill -INT`` without effect.
    Main thread only; the previous handlers come back afterwards."""
    previous: dict[int, Any] = {}
    try:
        for sig in (signal.SIGTERM, signal.SIGINT):
            previous[sig] = signal.signal(sig, _raise_interrupt)
    except ValueError:  # not the main thread: signals are not ours to change
        pass
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """A second Ctrl-C does not break the checkpoint being written (main thread only)."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: signals are not ours to change
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _exit_interrupted(runner: Any, resume_with: str | None) -> NoReturn:
    save = getattr(runner, "checkpoint", None)
    where = getattr(runner, "run_dir", None)
    if save is None:
        saved = "no checkpoint to save"
    else:
        try:
            with _sigint_ignored():
                save()
            saved = f"checkpoint saved in {where}" if where is not None else "checkpoint saved"
        except Exception as e:  # the run's earlier checkpoint stays; say why this one is missing
            saved = f"the checkpoint failed ({type(e).__name__}: {_one_line(e)}); the previous one is kept"
    tail = f"; resume with: {resume_with}" if resume_with else ""
    print(f"interrupted: {saved}{tail}", file=sys.stderr, flush=True)
    raise SystemExit(INTERRUPTED)


def command_line(module: str, argv: Sequence[str] | None = None) -> str:
    """``python -m <module> <args>`` as a shell would take it back (arguments with spaces quoted).

    ``argv``: the arguments (``None``: this process's ``sys.argv[1:]``).
    """
    args = list(sys.argv[1:] if argv is None else argv)
    return " ".join(["python", "-m", module, *(shlex.quote(a) for a in args)])


def resume_command(module: str, argv: Sequence[str] | None = None) -> str:
    """:func:`command_line` with ``--resume`` added (once), the command that continues the run."""
    args = list(sys.argv[1:] if argv is None else argv)
    return command_line(module, args if "--resume" in args else [*args, "--resume"])
