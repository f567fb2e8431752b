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

import argparse
from pathlib import Path

from sb3_avt.evaluation.comparison import comparison_markdown
from sb3_avt.evaluation.paper import PAPER_TABLES
from sb3_avt.evaluation.results_report import NORMALISED_PLOT, README, CollectedResults, write_report


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m sb3_avt.report",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--results", type=Path, default=Path("results"), help="the results folder (default: results)"
    )
    p.add_argument(
        "--method",
        action="append",
        default=[],
        metavar="FILE=KEY",
        help="the method of a results file (path relative to --results), e.g. student/nav.json=ours (repeatable)",
    )
    p.add_argument("--quiet", action="store_true", help="do not print the tables")
    return p


def main(argv: list[str] | None = None) -> CollectedResults:
    """Parse, collect the results, write the README and the plot, print the tables."""
    parser = _parser()
    args = parser.parse_args(argv)
    methods = {}
    for item in args.method:
        name, sep, key = item.partition("=")
        if not sep or not name or not key:
            parser.error(f"--method {item!r}: valid: FILE=KEY, e.g. student/nav.json=ours")
        methods[name] = key
    if not args.results.is_dir():
        parser.error(f"--results {args.results}: no such folder")
    _, found = write_report(args.results, methods)
    if not args.quiet:
        index = found.index()
        for table in PAPER_TABLES.values():
            print(f"## {table.title}\n")
            print(comparison_markdown(table, index))
    print(
        f"read {len(found.files)} JSON files ({len(found.skipped)} skipped); wrote "
        f"{args.results / README} and {args.results / NORMALISED_PLOT}"
    )
    return found


if __name__ == "__main__":
    main()
