"""Demo episode: the learned visual student tracks the target in the training room (plain by default, the shipped student's; ``--augment``: random textures and light).

    python -m sb3_avt.demo --out outputs/demo [--distractors 2] [--seed 0] [--steps 500]
    python -m sb3_avt.demo --tracker follower       # the hand-written privileged follower
    python -m sb3_avt.demo --scene urban --distractors 4   # an unseen scene (Urban City, Nav-4)

``--tracker student`` (the default) plays the distilled student of ``--zoo`` (default ``zoo/meta``:
the repository's, else the copy installed with the package) from its first-person camera alone; a
``--zoo`` that holds no pool or no student is an error (exit 2), never a silent switch.
``--tracker follower`` plays the privileged follower (which reads the grounded state) instead. Writes ``first_person.mp4`` (the tracker's
camera, upscaled), ``top_down.png`` (the room, the paths and the tracker's view cone) and
``metrics.json``, and prints the metrics line.
"""

from __future__ import annotations

from pathlib import Path

from sb3_avt.common.cli import output_folder, stage_parser
from sb3_avt.envs.scenes import SCENES
from sb3_avt.pool.zoo import ZooError
from sb3_avt.stages.demo import TRACKERS, run_demo


def main(argv: list[str] | None = None) -> dict:
    parser = stage_parser("sb3_avt.demo", __doc__)
    parser.add_argument("--out", type=output_folder, default=Path("outputs/demo"), help="output folder")
    parser.add_argument("--distractors", type=int, default=2, help="scripted distractors (0..4)")
    parser.add_argument("--seed", type=int, default=0, help="episode seed")
    parser.add_argument("--steps", type=int, default=500, help="episode length limit")
    parser.add_argument(
        "--image-size",
        type=int,
        default=120,
        help="camera image side (the follower's; a student reads its own)",
    )
    parser.add_argument(
        "--tracker",
        choices=TRACKERS,
        default="student",
        help="student: the pool's distilled student (default); follower: the hand-written privileged follower",
    )
    parser.add_argument("--zoo", default="zoo/meta", help="the pool holding the student (default: zoo/meta)")
    parser.add_argument(
        "--augment", action="store_true", help="random textures and light (default: the plain room)"
    )
    parser.add_argument(
        "--scene",
        choices=sorted(SCENES),
        default="simple_room",
        help="the training room (default) or an unseen scene (urban, parking), never trained on",
    )
    args = parser.parse_args(argv)
    if not 0 <= args.distractors <= 4 or args.steps < 1:
        parser.error(
            f"--distractors {args.distractors} (valid: 0..4) or --steps {args.steps} (valid: >= 1) invalid"
        )
    try:
        metrics = run_demo(
            args.out,
            args.distractors,
            args.seed,
            args.steps,
            args.image_size,
            args.tracker,
            args.zoo,
            args.augment,
            args.scene,
        )
    except (ValueError, ZooError) as e:
        parser.error(str(e))
    print(
        f"demo {metrics['tracker']}, {metrics['scene']} {metrics['setting']} seed {metrics['seed']}: AR {metrics['AR']:.1f}  EL {metrics['EL']}  "
        f"SR {metrics['SR']:.0f}  failure {metrics['failure']}  distractors-in-view/step "
        f"{metrics['distractors_in_view']:.2f}  -> {args.out}/first_person.mp4, top_down.png, metrics.json"
    )
    return metrics


if __name__ == "__main__":
    main()
