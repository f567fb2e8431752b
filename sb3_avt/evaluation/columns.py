"""Evaluating one tracker in the columns of the paper's tables, with a results file per scene.

The columns come from :data:`sb3_avt.evaluation.paper.PAPER_TABLES` (Simple Room Nav-0..4, the
ablation's Nav-4 and Meta-2, the transfer's Urban City Nav-4 and Parking Lot Nav-2), so that a
method's rows are measured exactly where the paper reports it. Each scene's rows go to one file in
the format of ``evaluate_meta``'s table (``{"tracker", "method", "scene", "rows": {...}}``, with the
wall-clock and process CPU seconds of each setting under ``timing``), which :mod:`sb3_avt.report` reads; the file is rewritten after every setting, so an interrupted run
keeps what it finished and a rerun adds to it.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

from sb3_avt.common.actors import Actor
from sb3_avt.common.file_lock import locked
from sb3_avt.envs.constants import MAX_STEPS
from sb3_avt.envs.observations import TrackerView
from sb3_avt.evaluation.meta import meta_tracker_table
from sb3_avt.evaluation.paper import PAPER_TABLES
from sb3_avt.measure.results import TableFile
from sb3_avt.measure.runner import Setting
from sb3_avt.pool.zoo import Zoo, ZooError


def table_columns(tables: Sequence[str]) -> list[tuple[str, str]]:
    """The ``(scene, setting)`` columns of ``tables`` (keys of ``PAPER_TABLES``), in order, each once.

    Raises:
        ValueError: an unknown table.
    """
    columns: list[tuple[str, str]] = []
    for key in tables:
        if key not in PAPER_TABLES:
            raise ValueError(f"unknown table {key!r}; valid: {list(PAPER_TABLES)}")
        for c in PAPER_TABLES[key].columns:
            if (c.scene, c.setting) not in columns:
                columns.append((c.scene, c.setting))
    return columns


def check_opponents(zoo: Zoo | None, columns: Sequence[tuple[str, str]]) -> None:
    """``ZooError`` unless ``zoo`` can field the target and distractors of every Meta-x column."""
    needs = sorted({s for _, s in columns if Setting.parse(s).kind == "meta"})
    if not needs:
        return
    if zoo is None:
        raise ZooError(f"settings {needs} draw target and distractors from a pool: give one")
    for role in ("target", "distractor"):
        if not zoo.entries(role):
            raise ZooError(
                f"pool {zoo.root} has no {role!r} snapshot for settings {needs}; "
                "draw the opponents from a meta-stage pool (e.g. zoo/meta)"
            )


def results_path(out: Path, method: str, scene: str) -> Path:
    """``<out>/<method>_<scene>.json``, the method's key made file-safe (``sarl+`` -> ``sarl_plus``,
    ``"Ours, pilot (50K)"`` -> ``ours_pilot_50k``)."""
    safe = re.sub(r"[^a-z0-9]+", "_", method.replace("+", "_plus").lower()).strip("_") or "tracker"
    return out / f"{safe}_{scene}.json"


def _kept(path: Path, header: Mapping[str, Any]) -> tuple[dict[str, Any], list[str], dict[str, Any]]:
    """Rows, commands and timing of an earlier run of the same tracker, method and rules at ``path``."""
    if not path.is_file():
        return {}, [], {}
    table = TableFile.read(path)
    old = table.to_dict()  # the fields and the extra keys side by side, as on disk
    same = ("tracker", "method", "episodes", "seed", "visibility", "deterministic", "max_steps", "collision")
    if any(old.get(k, DEFAULTS.get(k)) != header.get(k, DEFAULTS.get(k)) for k in same):
        return {}, [], {}
    return (
        dict(old.get("rows") or {}),
        [str(c) for c in old.get("commands") or []],
        dict(old.get("timing") or {}),
    )


#: Rules a file written before they were recorded was measured under.
DEFAULTS = {"collision": "contact"}

#: a finished column: ``((scene, setting), {row name: summary}, {"seconds", "cpu_seconds"})``
Measured = tuple[tuple[str, str], dict[str, Any], dict[str, float]]


class ColumnTasks(Protocol):
    """Runs columns as independent jobs and yields each as it finishes (in any order)."""

    def run(self, columns: Sequence[tuple[str, str]], options: Mapping[str, Any]) -> Iterator[Measured]: ...


def measure_column(
    tracker: Actor,
    opponents: Zoo | None,
    column: tuple[str, str],
    progress: bool = False,
    **options: Any,
) -> tuple[dict[str, Any], dict[str, float]]:
    """One ``(scene, setting)`` column's rows and its wall-clock and process CPU seconds.

    ``options``: ``n_episodes``, ``seed``, ``visibility``, ``view``, ``max_steps`` and
    ``collision``, as :func:`evaluate_columns` takes them.
    """
    scene, name = column
    setting = Setting.parse(name)
    nav = [setting.num_distractors] if setting.kind == "nav" else []
    meta = [setting.num_distractors] if setting.kind == "meta" else []
    wall, cpu = time.perf_counter(), time.process_time()
    n_episodes = options.pop("n_episodes")
    rows = meta_tracker_table(
        tracker,
        opponents,  # type: ignore[arg-type]  # read only for Meta-x columns (checked by the caller)
        n_episodes,
        nav=nav,
        meta=meta,
        scene=scene,
        progress=progress,
        **options,
    )
    return rows, {"seconds": time.perf_counter() - wall, "cpu_seconds": time.process_time() - cpu}


def evaluate_columns(
    tracker: Actor,
    columns: Sequence[tuple[str, str]],
    out: Path,
    header: Mapping[str, Any],
    opponents: Zoo | None = None,
    n_episodes: int = 100,
    seed: int = 0,
    visibility: str = "rays",
    view: TrackerView = TrackerView(),
    max_steps: int = MAX_STEPS,
    collision: str = "contact",
    progress: bool = True,
    on_row: Callable[[str, str, Mapping[str, Any]], None] | None = None,
    redo: bool = False,
    tasks: ColumnTasks | None = None,
) -> dict[str, dict[str, Any]]:
    """Evaluate ``tracker`` in each ``(scene, setting)`` column and write ``<out>/<method>_<scene>.json``.

    Args:
        tracker: the tracker, acting in all games at once (:func:`~sb3_avt.evaluation.batched.evaluate_batched`).
        columns: from :func:`table_columns`.
        out: the output folder.
        header: what each file records besides its rows: ``method`` (a key of
            :data:`~sb3_avt.evaluation.paper.METHODS`) and ``tracker`` at least, and the command.
        opponents: the pool Meta-x teams are drawn from (uniformly, every episode).
        n_episodes: episodes per setting.
        seed: episode and sampling seed of every setting.
        visibility: the "in view" rule.
        view: what the tracker reads (the state, its image, both; range readings for a meta
            tracker trained with them, its own motion for one trained with it); the files record it
            as ``observation``, ``image_size``, ``range_readings`` and ``tracker_motion``.
        max_steps: episode limit (the paper's 500).
        collision: which contacts are penalised (``"contact"``, as trained, or ``"players"``).
        progress: progress bars.
        on_row: called with ``(scene, setting name, summary)`` after each setting.
        redo: evaluate columns again that the file already holds for this tracker and these rules
            (by default they are kept and skipped, so a rerun resumes where a run stopped).
        tasks: runs the columns elsewhere, each an independent job (e.g.
            :class:`~sb3_avt.evaluation.ray_tasks.RayColumnTasks`, Ray tasks that load the tracker
            from its pool themselves); ``None``: one after another here, with ``tracker``. The
            files are written here either way, as the columns finish.

    Returns:
        ``{scene: {"Nav-0": summary, ...}}`` of the settings evaluated in this call.

    Each file is re-read and rewritten under a lock (:func:`~sb3_avt.common.file_lock.locked`), so
    two runs into one ``out`` keep every row either measured (of one tracker and rules; a run of
    another tracker or rules replaces the file, as before); with ``tasks`` one process writes them all.
    """
    check_opponents(opponents, columns)
    options: dict[str, Any] = {
        "n_episodes": n_episodes,
        "seed": seed,
        "visibility": visibility,
        "view": view,
        "max_steps": max_steps,
        "collision": collision,
    }
    # the files record the same rules, "episodes" for "n_episodes" and the view's fields for "view"
    rules = {k: v for k, v in options.items() if k not in ("n_episodes", "view")}
    header = {**header, "episodes": n_episodes, **rules, **view.env_kwargs()}
    todo: list[tuple[str, str]] = []
    for scene, name in columns:
        kept, _, _ = _kept(results_path(out, str(header["method"]), scene), header)
        if redo or Setting.parse(name).name not in {Setting.parse(k).name for k in kept}:
            todo.append((scene, name))
    if tasks is None:
        measured: Iterable[Measured] = (
            (column, *measure_column(tracker, opponents, column, progress=progress, **options))
            for column in todo
        )
    else:
        measured = tasks.run(todo, options)
    done: dict[str, dict[str, Any]] = {}
    for (scene, _), rows, seconds in measured:  # written here, one file at a time, as they finish
        path = results_path(out, str(header["method"]), scene)
        path.parent.mkdir(parents=True, exist_ok=True)
        with locked(path):  # another run writing this file waits: neither loses the other's rows
            kept, commands, timing = _kept(path, header)
            kept.update(rows)
            timing.update({key: {k: round(v, 1) for k, v in seconds.items()} for key in rows})
            command = str(header.get("command", ""))
            commands = [*commands, command] if command and command not in commands else commands
            table = {**header, "scene": scene, "commands": commands, "timing": timing, "rows": kept}
            TableFile.of(table).write(path)
        done.setdefault(scene, {}).update(rows)
        if on_row is not None:
            for key, summary in rows.items():
                on_row(scene, key, summary)
    return done
