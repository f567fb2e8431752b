"""Training curves of a run folder from its tensorboard events, as a picture for a results folder.

    python -m sb3_avt.evaluation.curves runs/distill --out results/student/training.png
    python -m sb3_avt.evaluation.curves runs/distill --tags train/kl episode/success --window 20
    python -m sb3_avt.evaluation.curves runs/distill --tags train/kl --x train/updates

Every stage logs to ``<run_dir>/tb``; tensorboard shows those curves live. This draws chosen
scalars (default: the distillation's KL, training-game success, return and episode length) against
the logged step, each with a moving average over ``window`` points, one panel per tag.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DISTILL_TAGS = ("train/kl", "episode/success", "episode/return", "episode/length")


def read_scalars(run_dir: str | Path, tags: Sequence[str]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{tag: (steps, values)}`` of every logged point under ``<run_dir>/tb`` in the order they were
    written (all event files: a resumed run's too). Points may share a step: the distillation logs
    its post-collection updates at the last collected step.

    Raises:
        ValueError: no event files, or a tag that none of them logged (the message lists the tags found).
    """
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    files = sorted((Path(run_dir) / "tb").glob("**/events.out.tfevents.*"))
    if not files:
        raise ValueError(f"no tensorboard events under {Path(run_dir) / 'tb'}")
    points: dict[str, list[tuple[float, int, float]]] = {t: [] for t in tags}
    found: set[str] = set()
    for path in files:
        events = EventAccumulator(str(path), size_guidance={"scalars": 0})
        events.Reload()
        logged = set(events.Tags().get("scalars", []))
        found |= logged
        for tag in logged & set(tags):
            points[tag] += [(e.wall_time, e.step, e.value) for e in events.Scalars(tag)]
    missing = [t for t in tags if not points[t]]
    if missing:
        raise ValueError(f"tags {missing} were not logged in {run_dir}; logged: {sorted(found)}")
    out = {}
    for tag, items in points.items():
        items.sort(key=lambda p: (p[0], p[1]))
        out[tag] = (np.array([p[1] for p in items]), np.array([p[2] for p in items]))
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
    scalars: dict[str, tuple[np.ndarray, np.ndarray]], window: int = 20, title: str = "", xlabel: str = "step"
) -> plt.Figure:
    """One panel per tag: the logged points, faint, and their moving average."""
    n = len(scalars)
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 3.4 * rows), squeeze=False)
    for ax, (tag, (steps, values)) in zip(axes.flat, scalars.items(), strict=False):
        ax.plot(steps, values, ".", alpha=0.25, markersize=3)
        ax.plot(steps, moving_average(values, window), lw=2, label=f"mean of last {window}")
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


def main(argv: list[str] | None = None) -> Path:
    """Parse, read the run's events, write the picture; returns its path."""
    parser = argparse.ArgumentParser(
        prog="python -m sb3_avt.evaluation.curves",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("run_dir", type=Path, help="a run folder (with tb/)")
    parser.add_argument("--tags", nargs="+", default=list(DISTILL_TAGS), help="scalars to draw")
    parser.add_argument("--window", type=int, default=20, help="moving-average points (default: 20)")
    parser.add_argument("--title", default="", help="the figure's title")
    parser.add_argument("--x", default="step", help="x axis: step (default) or a tag, e.g. train/updates")
    parser.add_argument("--out", type=Path, help="the PNG (default: <run_dir>/curves.png)")
    args = parser.parse_args(argv)
    if args.window < 1:
        parser.error(f"--window {args.window}: valid: a positive int")
    try:
        scalars = read_scalars(args.run_dir, args.tags)
        if args.x != "step":
            scalars = against(scalars, read_scalars(args.run_dir, [args.x])[args.x][1])
    except ValueError as e:
        parser.error(str(e))
    out = args.out or args.run_dir / "curves.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig = plot_curves(scalars, args.window, args.title, xlabel=args.x)
    tmp = out.with_name(f".{out.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(out)
    print(f"wrote {out}")
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
