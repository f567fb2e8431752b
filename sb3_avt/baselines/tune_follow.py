"""Tune the follow controller's gains on Nav-0 of the training room, with NanoTrack's boxes (issue 40).

    python -m sb3_avt.baselines.tune_follow --tracker nanotrack --episodes 5 --max-steps 200 \\
        --out results/baselines/follow_gains.json

1. The set-point is calibrated, not tuned: the median true box of the target 2.5 m straight ahead
   (:func:`~sb3_avt.baselines.tune.calibrate_boxes`): ``desired_height`` and ``desired_x``.
2. A grid over ``P_d`` x ``P_a`` x ``lost_score`` runs on Nav-0 (120x120 images), each point for
   ``--episodes`` episodes of at most ``--max-steps`` steps, on tuning seeds 8,000,000 and up: the
   held-out seeds of the evaluation (9,000,000 and up) are refused.
3. The point with the highest AR (ties by SR) is written to ``--out`` under ``"follow"``, with the
   grid, the set-point, the command and the wall and CPU seconds (the grids of the entry it
   replaces are kept under ``earlier_grids``). The one controller then drives
   every two-stage tracker of the follow rows (NanoTrack and the oracle).
"""

from __future__ import annotations

import argparse
import itertools
import shlex
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from sb3_avt.baselines.box_controller import save_gains
from sb3_avt.baselines.follow_controller import DEFAULT_FOLLOW_GAINS, FOLLOW, FollowController
from sb3_avt.baselines.tune import calibrate_boxes
from sb3_avt.baselines.two_stage import TWO_STAGE_TRACKERS, TwoStageTracker
from sb3_avt.common.cli import output_file, positive_int, stage_parser
from sb3_avt.measure.results import GainsFile
from sb3_avt.measure.runner import evaluate

GRID_P_DISTANCE = (0.5, 1.0, 2.0)
GRID_P_ANGULAR = (90.0, 180.0)
GRID_LOST_SCORE = (0.0, 0.5)
#: First tuning seed, and the first held-out seed that tuning must never reach.
TUNE_SEED = 8_000_000
HELD_OUT_SEED = 9_000_000


def check_tuning_seeds(seed: int, episodes: int) -> None:
    """Refuse tuning seeds that reach the held-out evaluation seeds (9,000,000 and up).

    Raises:
        ValueError: ``seed .. seed + episodes - 1`` overlaps ``[9,000,000, ...)``.
    """
    if seed + episodes > HELD_OUT_SEED:
        raise ValueError(
            f"tuning seeds {seed}..{seed + episodes - 1} reach the held-out seeds {HELD_OUT_SEED}+; "
            f"valid: seed + episodes <= {HELD_OUT_SEED} (default seed {TUNE_SEED})"
        )


def tune_follow(
    tracker: str = "nanotrack",
    p_distance: Sequence[float] = GRID_P_DISTANCE,
    p_angular: Sequence[float] = GRID_P_ANGULAR,
    lost_score: Sequence[float] = GRID_LOST_SCORE,
    episodes: int = 5,
    max_steps: int = 200,
    seed: int = TUNE_SEED,
    weights: str | Path | None = None,
    log: Callable[[str], Any] | None = None,
) -> dict[str, Any]:
    """Grid search of the follow controller on Nav-0 (image observation, simple room).

    Args:
        tracker: the box source while tuning (one of :data:`TWO_STAGE_TRACKERS`).
        p_distance, p_angular, lost_score: the grid's values of each gain.
        episodes: episodes per grid point (seeds ``seed .. seed + episodes - 1``, the same for all).
        max_steps: episode length limit while tuning.
        seed: first episode seed (below the held-out seeds, :func:`check_tuning_seeds`).
        weights: NanoTrack's weights folder.
        log: called with a line of text after each grid point (e.g. ``print``).

    Returns:
        ``{"controller": the best FollowController, "grid": rows of {gains, AR, EL, SR},
        "set_point": ..., "seconds": wall, "cpu_seconds": this process's CPU}``.

    Raises:
        ValueError: a bad tracker, gain or seed, or NanoTrack's weights missing.
    """
    check_tuning_seeds(seed, episodes)
    TwoStageTracker(tracker, weights=weights)  # a bad name or missing weights fail before any work
    boxes = calibrate_boxes()
    set_point = {"desired_height": boxes["desired_height"], "desired_x": boxes["desired_x"]}
    env_kwargs = {"observation": "image", "image_size": 120, "max_steps": max_steps}
    rows: list[dict[str, Any]] = []
    start, cpu = time.perf_counter(), time.process_time()
    for pd, pa, ls in itertools.product(p_distance, p_angular, lost_score):
        controller = FollowController(p_distance=pd, p_angular=pa, lost_score=ls, **set_point)
        actor = TwoStageTracker(tracker, controller, weights=weights)
        s = evaluate(
            actor, "nav-0", n_episodes=episodes, seed=seed, env_kwargs=env_kwargs, progress=False
        ).summary
        rows.append(
            {"p_distance": pd, "p_angular": pa, "lost_score": ls, "AR": s["AR"], "EL": s["EL"], "SR": s["SR"]}
        )
        if log is not None:
            log(
                f"{tracker} P_d={pd:g} P_a={pa:g} lost_score={ls:g}: AR {s['AR']:.1f} EL {s['EL']:.0f} SR {s['SR']:.2f}"
            )
    best = max(rows, key=lambda r: (r["AR"], r["SR"]))
    controller = FollowController(
        best["p_distance"], best["p_angular"], lost_score=best["lost_score"], **set_point
    )
    return {
        "controller": controller,
        "grid": rows,
        "set_point": set_point,
        "seconds": time.perf_counter() - start,
        "cpu_seconds": time.process_time() - cpu,
    }


def _earlier_grids(path: Path) -> list[dict[str, Any]]:
    """The grids of the entry ``path`` holds now (and of those before it), kept when it is replaced."""
    previous = GainsFile.read(path).trackers.get(FOLLOW) if path.exists() else None
    if previous is None:
        return []
    kept = ("seeds", "episodes_per_point", "max_steps", "grid", "seconds", "cpu_seconds", "command")
    return [*previous.get("earlier_grids", []), {k: previous.get(k) for k in kept}]


def _parser() -> argparse.ArgumentParser:
    p = stage_parser("sb3_avt.baselines.tune_follow", __doc__)
    p.add_argument("--tracker", choices=TWO_STAGE_TRACKERS, default="nanotrack")
    p.add_argument(
        "--nanotrack-weights",
        type=Path,
        help="NanoTrack's ONNX folder (default: $SB3_AVT_NANOTRACK, else ../shared/third_party/nanotrack)",
    )
    p.add_argument("--episodes", type=positive_int, default=5, help="episodes per grid point (default: 5)")
    p.add_argument(
        "--max-steps", type=positive_int, default=200, help="episode limit while tuning (default: 200)"
    )
    p.add_argument("--seed", type=int, default=TUNE_SEED, help=f"first episode seed (default: {TUNE_SEED})")
    p.add_argument("--p-distance", type=float, nargs="+", default=list(GRID_P_DISTANCE))
    p.add_argument("--p-angular", type=float, nargs="+", default=list(GRID_P_ANGULAR))
    p.add_argument("--lost-score", type=float, nargs="+", default=list(GRID_LOST_SCORE))
    p.add_argument("--out", type=output_file, default=DEFAULT_FOLLOW_GAINS)
    return p


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Parse, check every value before any work, tune, and store the best controller under ``"follow"``."""
    import cv2

    cv2.setNumThreads(1)  # one core: OpenCV's own thread pool would fight the other workers
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        check_tuning_seeds(args.seed, args.episodes)
        for pd, pa, ls in itertools.product(args.p_distance, args.p_angular, args.lost_score):
            FollowController(p_distance=pd, p_angular=pa, lost_score=ls)
        TwoStageTracker(args.tracker, weights=args.nanotrack_weights)
    except ValueError as e:
        parser.error(str(e))
    out = tune_follow(
        args.tracker,
        args.p_distance,
        args.p_angular,
        args.lost_score,
        args.episodes,
        args.max_steps,
        args.seed,
        args.nanotrack_weights,
        log=lambda line: print(line, flush=True),
    )
    argv_used = argv if argv is not None else sys.argv[1:]
    info = {
        "tuned_on": f"nav-0, simple_room, image 120x120, boxes of {args.tracker}",
        "episodes_per_point": args.episodes,
        "max_steps": args.max_steps,
        "seeds": f"{args.seed}..{args.seed + args.episodes - 1}",
        "set_point": out["set_point"],
        "grid": out["grid"],
        "seconds": round(out["seconds"], 1),
        "cpu_seconds": round(out["cpu_seconds"], 1),
        "command": shlex.join(["python", "-m", "sb3_avt.baselines.tune_follow", *argv_used]),
    }
    info["earlier_grids"] = _earlier_grids(args.out)
    save_gains(args.out, FOLLOW, out["controller"], {}, info)
    print(f"best follow controller: {out['controller'].to_dict()}; written to {args.out}")
    return out


if __name__ == "__main__":
    main()
