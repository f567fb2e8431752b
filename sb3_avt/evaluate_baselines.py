"""Evaluate the two-stage baselines (passive tracker + box controller) and write their tables.

    python -m sb3_avt.evaluate_baselines --tracker csrt --suite nav --episodes 100 --out results/baselines
    python -m sb3_avt.evaluate_baselines --tracker csrt --suite transfer --episodes 100 --out results/baselines
    python -m sb3_avt.evaluate_baselines --tracker nanotrack --controller follow --seed 9000000 --out results/baselines
    python -m sb3_avt.evaluate_baselines --report --out results/baselines

Trackers: OpenCV's ``csrt``, ``kcf``, ``mil``; the deep Siamese ``nanotrack`` (its two ONNX files
from ``--nanotrack-weights DIR``, else ``$SB3_AVT_NANOTRACK``, else ``../shared/third_party/nanotrack``;
a missing folder is one line naming it and where to get the files, exit 2); and ``oracle``, the
target's true box from the segmentation every step (privileged, ours only). ``--controller box``
is the paper's (gains per tracker, ``--gains``); ``--controller follow`` also keeps the distance
(one controller for every tracker, ``--follow-gains``, tuned by ``python -m sb3_avt.baselines.tune_follow``)
and writes ``<out>/<tracker>_follow_<suite>.json``.

Suites: ``nav`` runs ``--settings`` (default Nav-0..4) in the simple room and writes
``<out>/<tracker>_nav.json``; ``transfer`` runs the unseen scenes, Urban City with 4 distractors
(``urban/nav-4``) and Parking Lot with 2 (``parking/nav-2``), and writes ``<out>/<tracker>_transfer.json``.
Results already in a file for other settings are kept, so a suite can be finished in several runs.
The tracker observes the 120x120 image; its gains come from ``--gains`` (written by
``python -m sb3_avt.baselines.tune``, tuned on Nav-0 only). Episode ``i`` uses env seed ``seed + i``.
``--report`` writes ``<out>/README.md`` from the JSON files present. ``--videos DIR`` also replays
the first lost and mislead episodes of each setting into ``DIR/<tracker>/<scene>/``; with
``--videos-only`` it replays those of a suite already in ``<out>`` and evaluates nothing.
"""

from __future__ import annotations

from sb3_avt.stages.baselines import make_parser, run


def main(argv: list[str] | None = None) -> dict:
    parser = make_parser(__doc__)
    return run(parser, parser.parse_args(argv), argv)


if __name__ == "__main__":
    main()
