"""Training curves of a run folder from its tensorboard events, as a picture for a results folder.

``python -m sb3_avt.curves`` (``sb3-avt curves``) runs :func:`main`, and so does this module:

    python -m sb3_avt.reporting.curves runs/distill --out results/student/training.png
    python -m sb3_avt.reporting.curves runs/distill --tags train/kl episode/success --window 20
    python -m sb3_avt.reporting.curves runs/distill --tags train/kl --x train/updates
    python -m sb3_avt.reporting.curves runs/a runs/b --labels first second --tags train/kl --x train/updates
    python -m sb3_avt.reporting.curves runs/distill_cpu runs/baselines_cpu/no_teacher \
        --labels student "w/o teacher-student" --tags "episode_pool/success|selfplay/success" --x wall

Every stage logs to ``<run_dir>/tb``; tensorboard shows those curves live. This draws chosen
scalars (default: the distillation's KL, training-game success, return and episode length) against
the logged step, each with a moving average over ``window`` points, one panel per tag. Event files
in sub-folders of ``tb`` are separate series (SB3 logs each self-play role to its own folder, e.g.
``tb/tracker_1`` and ``tb/target_1``): one line per series, never merged into one.

Runs of different stages log the same quantity under different tags: ``"a|b"`` draws whichever of
``a`` and ``b`` a run logged (the first found), in one panel. ``--x wall`` draws against minutes of
wall clock since the run's first logged point (a resumed run's pause included), the axis on which
runs at equal compute are compared.

    python -m sb3_avt.train_meta ... && python -m sb3_avt.reporting.curves runs/meta \
        --tags rollout/ep_rew_mean train/entropy_loss
"""

from __future__ import annotations

import re
import sys
from collections.abc import Sequence
from pathlib import Path

import matplotlib

from sb3_avt.common.cli import output_file, stage_parser

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DISTILL_TAGS = ("train/kl", "episode/success", "episode/return", "episode/length")


def series_name(run_dir: str | Path, event_file: Path) -> str:
    """The series an event file belongs to: its folder under ``<run_dir>/tb`` without SB3's run
    counter (``tb/tracker_1/...`` -> ``"tracker"``), ``""`` for files directly in ``tb``."""
    folder = event_file.parent.relative_to(Path(run_dir) / "tb").as_posix()
    return "" if folder == "." else re.sub(r"_\d+$", "", folder)


def read_series(
    run_dir: str | Path, tags: Sequence[str], x: str = "step"
) -> dict[str, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """``{tag: {series: (xs, values)}}`` of every logged point under ``<run_dir>/tb``, each
    series (see :func:`series_name`) in the order its points were written (a resumed run's event
    files too). Points may share a step: the distillation logs its post-collection updates at the
    last collected step. A tag ``"a|b"`` is read as the first of ``a``, ``b`` that the run logged.

    ``x``: ``"step"`` (the logged step) or ``"wall"`` (minutes since the run's first logged point).

    Raises:
        ValueError: no event files, an unknown ``x``, or a tag that none of them logged (the message
            lists the tags found).
    """
    if x not in ("step", "wall"):
        raise ValueError(f"x={x!r} invalid; valid: 'step', 'wall'")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    files = sorted((Path(run_dir) / "tb").glob("**/events.out.tfevents.*"))
    if not files:
        raise ValueError(f"no tensorboard events under {Path(run_dir) / 'tb'}")
    loaded = []
    for path in files:
        events = EventAccumulator(str(path), size_guidance={"scalars": 0})
        events.Reload()
        loaded.append((series_name(run_dir, path), events, set(events.Tags().get("scalars", []))))
    found = set().union(*(logged for _, _, logged in loaded))
    chosen = {tag: next((t for t in tag.split("|") if t in found), None) for tag in tags}
    missing = [tag for tag, t in chosen.items() if t is None]
    if missing:
        raise ValueError(f"tags {missing} were not logged in {run_dir}; logged: {sorted(found)}")
    points: dict[str, dict[str, list[tuple[float, int, float]]]] = {t: {} for t in tags}
    for name, events, logged in loaded:
        for tag in tags:
            if chosen[tag] in logged:
                points[tag].setdefault(name, []).extend(
                    (e.wall_time, e.step, e.value) for e in events.Scalars(chosen[tag])
                )
    first_points = (p[0] for by_series in points.values() for pts in by_series.values() for p in pts)
    start = min(min(events.FirstEventTimestamp() for _, events, _ in loaded), min(first_points))
    out: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]] = {}
    for tag, by_series in points.items():
        out[tag] = {}
        for name in sorted(by_series):
            items = sorted(by_series[name], key=lambda p: (p[0], p[1]))
            xs = [p[1] for p in items] if x == "step" else [(p[0] - start) / 60.0 for p in items]
            out[tag][name] = (np.array(xs), np.array([p[2] for p in items]))
    return out


def read_scalars(run_dir: str | Path, tags: Sequence[str]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{tag: (steps, values)}`` for tags logged by one series (see :func:`read_series`).

    Raises:
        ValueError: as :func:`read_series`, or a tag logged by several series (they are not merged).
    """
    out = {}
    for tag, by_series in read_series(run_dir, tags).items():
        if len(by_series) > 1:
            raise ValueError(
                f"{tag} is logged by several series {sorted(by_series)}; read_series keeps them apart"
            )
        out[tag] = next(iter(by_series.values()))
    return out


def against(
    scalars: dict[str, tuple[np.ndarray, np.ndarray]], x: np.ndarray
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The same curves drawn against ``x`` (the values of another tag logged with each point, e.g.
    ``train/updates``), for tags logged as often as it; ``ValueError`` otherwise."""
    bad = [t for t, (_, v) in scalars.items() if len(v) != len(x)]
    if bad:
        raise ValueError(f"tags {bad} were not logged once per point of the x tag ({len(x)} points)")
    return {t: (x, v) for t, (_, v) in scalars.items()}


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Mean of the last ``window`` values at each point (fewer at the start)."""
    if window < 1:
        raise ValueError(f"window={window!r} invalid; valid: a positive int")
    sums = np.cumsum(np.insert(values.astype(float), 0, 0.0))
    idx = np.arange(1, len(values) + 1)
    lo = np.maximum(idx - window, 0)
    return (sums[idx] - sums[lo]) / (idx - lo)


def plot_curves(
    scalars: dict[str, tuple[np.ndarray, np.ndarray] | dict[str, tuple[np.ndarray, np.ndarray]]],
    window: int = 20,
    title: str = "",
    xlabel: str = "step",
) -> plt.Figure:
    """One panel per tag: the logged points, faint, and their moving average; a tag's value is one
    ``(steps, values)`` curve or ``{series: (steps, values)}``, drawn as one line per series."""
    n = len(scalars)
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 3.4 * rows), squeeze=False)
    for ax, (tag, curves) in zip(axes.flat, scalars.items(), strict=False):
        by_series = curves if isinstance(curves, dict) else {"": curves}
        for name, (steps, values) in by_series.items():
            dots = ax.plot(steps, values, ".", alpha=0.25, markersize=3)[0]
            label = f"{name}: mean of last {window}" if name else f"mean of last {window}"
            ax.plot(steps, moving_average(values, window), lw=2, color=dots.get_color(), label=label)
        ax.set_title(tag)
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def _read(run_dir: Path, tags: list[str], x: str) -> dict[str, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """``{tag: {series: curve}}`` of one run, against ``x`` (``"step"`` or a tag)."""
    if x in ("step", "wall"):
        return read_series(run_dir, tags, x)
    drawn = against(read_scalars(run_dir, tags), read_scalars(run_dir, [x])[x][1])
    return {tag: {"": curve} for tag, curve in drawn.items()}


def main(argv: list[str] | None = None) -> Path:
    """Parse, read the runs' events, write the picture; returns its path."""
    parser = stage_parser("sb3_avt.curves", __doc__)
    parser.add_argument(
        "run_dir", type=Path, nargs="+", help="run folders (with tb/); several: one line each"
    )
    parser.add_argument("--labels", nargs="+", help="a name per run folder (default: the folders' names)")
    parser.add_argument("--tags", nargs="+", default=list(DISTILL_TAGS), help="scalars to draw")
    parser.add_argument("--window", type=int, default=20, help="moving-average points (default: 20)")
    parser.add_argument("--title", default="", help="the figure's title")
    parser.add_argument(
        "--x",
        default="step",
        help="x axis: step (default), wall (minutes since the run's first point) or a tag, e.g. train/updates",
    )
    parser.add_argument("--out", type=output_file, help="the PNG (default: <first run_dir>/curves.png)")
    args = parser.parse_args(argv)
    if args.window < 1:
        parser.error(f"--window {args.window}: valid: a positive int")
    labels = args.labels or [r.name for r in args.run_dir]
    if len(labels) != len(args.run_dir):
        parser.error(
            f"--labels gives {len(labels)} names for {len(args.run_dir)} run folders; valid: one per folder"
        )
    try:
        runs = [_read(r, args.tags, args.x) for r in args.run_dir]
    except ValueError as e:
        parser.error(str(e))
    if len(runs) == 1:
        scalars: dict = {t: s if len(s) > 1 or "" not in s else s[""] for t, s in runs[0].items()}
    else:
        scalars = {
            tag: {
                f"{label}/{name}" if name else label: c
                for label, run in zip(labels, runs, strict=True)
                for name, c in run[tag].items()
            }
            for tag in args.tags
        }
    out = args.out or args.run_dir[0] / "curves.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    xlabel = "minutes of wall clock" if args.x == "wall" else args.x
    fig = plot_curves(scalars, args.window, args.title, xlabel=xlabel)
    tmp = out.with_name(f".{out.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(out)
    print(f"wrote {out}")
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
