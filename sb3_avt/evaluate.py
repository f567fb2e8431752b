"""Evaluate a tracker in the paper's settings: AR, EL, SR, the mislead / lost split and Freq.

    python -m sb3_avt.evaluate --tracker follower --settings nav-0 nav-1 nav-2 nav-3 nav-4 \\
        --episodes 100 --seed 0 --scene simple_room --out results/follower_nav.json
    python -m sb3_avt.evaluate --model runs/tracker.zip --settings nav-2 --out results/tracker.json
    python -m sb3_avt.evaluate --zoo zoo/meta --settings nav-4 --videos results/videos/meta
    python -m sb3_avt.evaluate --zoo zoo/meta --pool-tracker student --settings nav-4 --videos results/videos/student

Trackers: ``follower`` (the privileged hand-written controller, grounded state), ``planner`` (the
follower planning A* paths around the episode's walls and obstacles: it reads the map), ``random``, a
pool's tracker with ``--zoo`` (``--pool-tracker meta``, ``student`` or ``latest``; it reads what
its observation space says, the camera at its own image size for a visual one), or an SB3
checkpoint given with ``--model`` (PPO or RecurrentPPO; actions are sampled, as the SPEC's
evaluation does, unless ``--deterministic``). Nothing is unpickled: ``--model`` reads the file's
policy class, spaces and parameters the way a pool entry is read
(:func:`sb3_avt.pool.untrusted.load_untrusted_policy`), and refuses a file that describes them
only by a pickle. Episode ``i`` of every setting uses env seed ``seed + i``. Settings
``nav-x`` script the target and ``x`` distractors with the navigator; ``meta-x`` settings need
opponent policies, which this entry point does not load (call
:func:`sb3_avt.measure.runner.evaluate` with ``opponents=``, or use ``sb3_avt.evaluate_meta``).
``--videos DIR`` replays the first failures of each kind and writes their videos
(:mod:`sb3_avt.evaluation.videos`).
"""

from __future__ import annotations

from sb3_avt.measure.runner import EvaluationResult
from sb3_avt.stages.settings import make_parser, run


def main(argv: list[str] | None = None) -> dict[str, EvaluationResult]:
    """Parse, build the tracker, evaluate each setting, print the table and save the JSON."""
    parser = make_parser(__doc__)
    return run(parser, parser.parse_args(argv), argv)


if __name__ == "__main__":
    main()
