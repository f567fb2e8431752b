"""Regenerate the report of a results folder: the paper's tables beside ours, and the plots.

    python -m sb3_avt.report --results results

Reads every JSON file under ``--results`` that the stage entry points wrote (``evaluate_meta``:
``meta/meta_tracker.json`` and ``meta/curriculum.json``; ``evaluate``: e.g. ``follower/nav.json``;
the two-stage baselines: ``baselines/*.json``; adversarial testing: ``adversarial/``) and writes
``README.md`` there. It leads with the shipped methods that ``results/shipped.yaml`` names (role,
results files, budget): the paper's student and teacher beside the shipped ones and the best
shipped baseline, SR per setting (``sr_by_setting.png``), then each paper table (Simple Room
Nav-0..4, the ablations, the transfer scenes) with the paper's rows and the shipped methods' only,
each labelled with its budget; every other row is in a history section at the end that links each
study folder. It also writes ``files.md`` (every file read and the commands that made it) and
``normalised_reward.png``. It trains and evaluates nothing, so it runs in seconds; files it cannot
read are skipped with a warning.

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
