"""Tune the box controller's gains for one passive tracker, on Nav-0 only (the paper's protocol).

    python -m sb3_avt.baselines.tune --tracker csrt --episodes 5 --max-steps 200 \\
        --out results/baselines/gains.json

1. The set-point is calibrated, not tuned: the true box of the target standing 2.5 m straight ahead
   (the reward's expected pose), rendered for 16 headings of the target; the median area fraction
   is ``desired_area`` and the median horizontal centre ``desired_x``.
2. A grid over ``P_l`` x ``P_a`` (and over alternative OpenCV parameters of the tracker, e.g. KCF's
   failure threshold, with ``--params``) is run on Nav-0 with the 120x120 image observation, each
   point for ``--episodes`` episodes of at most ``--max-steps`` steps (shorter than the 500 of the
   evaluation, to keep tuning at about ten minutes a tracker on one core). Episode seeds start at
   10000, so tuning never sees an evaluation layout (those use seeds 0..99).
3. The point with the highest mean episode reward (AR, ties by SR) is written to ``--out`` under
   the tracker's name, with the whole grid, the set-point and the command.
"""

from __future__ import annotations

import argparse
import itertools
import json
import shlex
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sb3_avt.baselines.box_controller import BoxController, save_gains
from sb3_avt.baselines.two_stage import PASSIVE_TRACKERS, TwoStageTracker
from sb3_avt.common.cli import output_file, stage_parser
from sb3_avt.envs import parallel_env
from sb3_avt.envs.constants import RHO_STAR
from sb3_avt.measure.runner import evaluate

GRID_P_LINEAR = (0.0, 1.0, 2.0, 4.0)
GRID_P_ANGULAR = (45.0, 90.0, 180.0)
TUNE_SEED = 10_000
DEFAULT_GAINS_PATH = Path("results/baselines/gains.json")


def calibrate_boxes(image_size: int = 120, headings: int = 16) -> dict[str, float]:
    """The median true box of the target 2.5 m straight ahead: ``desired_area``, ``desired_x``, ``desired_height``.

    The area is a fraction of the image, ``x`` of its width and the height of its height; the
    median runs over ``headings`` evenly spaced headings of the target (its box is about twice as
    wide seen from the front as from the side; its height hardly changes).
    """
    env = parallel_env(num_distractors=0, scripted=("target",), observation="image", image_size=image_size)
    try:
        env.reset(seed=0)
        areas, centres, heights = [], [], []
        for heading in np.linspace(-np.pi, np.pi, headings, endpoint=False):
            env.set_world_poses(np.array([[0.0, 0.0, 0.0], [RHO_STAR, 0.0, heading]]))
            box = env.target_box()
            if box is None:  # cannot happen in the open room; guards a changed scene
                raise RuntimeError("calibration: the target 2.5 m ahead is not in the tracker's view")
            x, _, w, h = box
            areas.append(w * h / image_size**2)
            centres.append((x + w / 2.0) / image_size)
            heights.append(h / image_size)
    finally:
        env.close()
    return {
        "desired_area": float(np.median(areas)),
        "desired_x": float(np.median(centres)),
        "desired_height": float(np.median(heights)),
    }


def calibrate_set_point(image_size: int = 120, headings: int = 16) -> tuple[float, float]:
    """``(desired_area, desired_x)`` of :func:`calibrate_boxes`, the paper's controller's set-point."""
    boxes = calibrate_boxes(image_size, headings)
    return boxes["desired_area"], boxes["desired_x"]


def tune_gains(
    tracker: str,
    p_linear: Sequence[float] = GRID_P_LINEAR,
    p_angular: Sequence[float] = GRID_P_ANGULAR,
    params_grid: Sequence[Mapping[str, Any]] = ({},),
    episodes: int = 5,
    max_steps: int = 200,
    seed: int = TUNE_SEED,
    set_point: tuple[float, float] | None = None,
    log: Any = None,
) -> dict[str, Any]:
    """Grid search of the box controller on Nav-0 (image observation, simple room).

    Args:
        tracker: ``"csrt"``, ``"kcf"`` or ``"mil"``.
        p_linear: values of ``P_l`` (m/s per unit relative area error).
        p_angular: values of ``P_a`` (deg/s per unit horizontal error).
        params_grid: OpenCV parameter sets of the tracker to try (``{}``: OpenCV's defaults).
        episodes: episodes per grid point (seeds ``seed .. seed + episodes - 1``, the same for all).
        max_steps: episode length limit while tuning.
        seed: first episode seed.
        set_point: ``(desired_area, desired_x)``; ``None`` calibrates it (:func:`calibrate_set_point`).
        log: called with a line of text after each grid point (e.g. ``print``).

    Returns:
        ``{"controller": best BoxController, "params": its OpenCV parameters, "grid": rows of
        {p_linear, p_angular, params, AR, EL, SR}, "set_point": ..., "seconds": ...}``.
    """
    if tracker not in PASSIVE_TRACKERS:
        raise ValueError(f"unknown passive tracker {tracker!r}; valid: {sorted(PASSIVE_TRACKERS)}")
    area, centre = set_point if set_point is not None else calibrate_set_point()
    env_kwargs = {"observation": "image", "max_steps": max_steps}
    rows: list[dict[str, Any]] = []
    start = time.perf_counter()
    for params, pl, pa in itertools.product(params_grid, p_linear, p_angular):
        controller = BoxController(p_linear=pl, p_angular=pa, desired_area=area, desired_x=centre)
        result = evaluate(
            TwoStageTracker(tracker, controller, params),
            "nav-0",
            n_episodes=episodes,
            seed=seed,
            env_kwargs=env_kwargs,
            progress=False,
        )
        s = result.summary
        rows.append(
            {
                "p_linear": pl,
                "p_angular": pa,
                "params": dict(params),
                "AR": s["AR"],
                "EL": s["EL"],
                "SR": s["SR"],
            }
        )
        if log is not None:
            log(
                f"{tracker} P_l={pl:g} P_a={pa:g} params={dict(params)}: AR {s['AR']:.1f} EL {s['EL']:.0f} SR {s['SR']:.2f}"
            )
    best = max(rows, key=lambda r: (r["AR"], r["SR"]))
    controller = BoxController(best["p_linear"], best["p_angular"], area, centre)
    return {
        "controller": controller,
        "params": best["params"],
        "grid": rows,
        "set_point": {"desired_area": area, "desired_x": centre},
        "seconds": time.perf_counter() - start,
    }


def _parser() -> argparse.ArgumentParser:
    p = stage_parser("sb3_avt.baselines.tune", __doc__)
    p.add_argument("--tracker", choices=sorted(PASSIVE_TRACKERS), required=True)
    p.add_argument("--episodes", type=int, default=5, help="episodes per grid point (default: 5)")
    p.add_argument("--max-steps", type=int, default=200, help="episode limit while tuning (default: 200)")
    p.add_argument("--seed", type=int, default=TUNE_SEED, help=f"first episode seed (default: {TUNE_SEED})")
    p.add_argument("--p-linear", type=float, nargs="+", default=list(GRID_P_LINEAR))
    p.add_argument("--p-angular", type=float, nargs="+", default=list(GRID_P_ANGULAR))
    p.add_argument(
        "--params",
        nargs="+",
        default=["{}"],
        help="OpenCV parameter sets to try, as JSON, e.g. '{}' '{\"detect_thresh\": 0.15}' (default: {})",
    )
    p.add_argument("--out", type=output_file, default=DEFAULT_GAINS_PATH)
    return p


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Parse, tune, print the grid and store the best gains under the tracker's name."""
    import cv2

    cv2.setNumThreads(1)  # one core: OpenCV's own thread pool would fight the other workers
    parser = _parser()
    args = parser.parse_args(argv)
    if args.episodes < 1 or args.max_steps < 1:
        parser.error("--episodes and --max-steps: valid: positive ints")
    try:
        params_grid = [json.loads(text) for text in args.params]
    except json.JSONDecodeError as e:
        parser.error(f"--params: not JSON ({e})")
    out = tune_gains(
        args.tracker,
        args.p_linear,
        args.p_angular,
        params_grid,
        episodes=args.episodes,
        max_steps=args.max_steps,
        seed=args.seed,
        log=lambda line: print(line, flush=True),
    )
    command = shlex.join(
        ["python", "-m", "sb3_avt.baselines.tune", *(argv if argv is not None else sys.argv[1:])]
    )
    info = {
        "tuned_on": "nav-0, simple_room, image 120x120",
        "episodes_per_point": args.episodes,
        "max_steps": args.max_steps,
        "seeds": f"{args.seed}..{args.seed + args.episodes - 1}",
        "set_point": out["set_point"],
        "grid": out["grid"],
        "seconds": round(out["seconds"], 1),
        "command": command,
    }
    save_gains(args.out, args.tracker, out["controller"], out["params"], info)
    print(
        f"best for {args.tracker}: {out['controller'].to_dict()} params {out['params']}; written to {args.out}"
    )
    return out


if __name__ == "__main__":
    main()
