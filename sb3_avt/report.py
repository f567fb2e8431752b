"""Regenerate the report of a results folder: the paper's tables beside ours, and the plots.

    python -m sb3_avt.report --results results

Reads every JSON file under ``--results`` that the stage entry points wrote (``evaluate_meta``:
``meta/meta_tracker.json`` and ``meta/curriculum.json``; ``evaluate``: e.g. ``follower/nav.json``;
the two-stage baselines: ``baselines/*.json``; adversarial testing: ``adversarial/``) and writes
``README.md`` there, with the Simple Room Nav-0..4 table (teacher row included), the ablation table
(Nav-4, Meta-2) and the transfer table (Urban City, Parking Lot), each method's AR / EL / SR beside
the paper's figures, our mislead / lost split and normalised reward, the curriculum, and links to
the plots; and ``normalised_reward.png`` (normalised reward against the number of distractors).
It trains and evaluates nothing, so it runs in seconds. Rows with no results yet read
"not measured"; files it cannot read are skipped with a warning.

A results file's method comes from its metadata (``method``, else ``tracker``) or its file name;
``--method FILE=KEY`` sets it (keys: teacher, ours, no_curriculum, no_teacher_student,
no_attention, csrt, kcf, mil, follower, random).
"""

from __future__ import annotations

from sb3_avt.reporting.results_readme import CollectedResults
from sb3_avt.stages.report import make_parser, run


def main(argv: list[str] | None = None) -> CollectedResults:
    parser = make_parser(__doc__)
    return run(parser, parser.parse_args(argv), argv)


if __name__ == "__main__":
    main()
