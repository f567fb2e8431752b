"""The ``report`` stage: ``results/README.md`` and the normalised-reward plot from the results files.

:func:`make_parser` declares its options (``description``: the entry point's docstring); :func:`run`
collects the results, writes the README and the plot and prints the tables.
``python -m sb3_avt.report`` only parses and calls these.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sb3_avt.common.cli import stage_parser
from sb3_avt.evaluation.paper import PAPER_TABLES
from sb3_avt.reporting.comparison import comparison_markdown
from sb3_avt.reporting.results_readme import NORMALISED_PLOT, README, CollectedResults, write_report


def make_parser(description: str = __doc__) -> argparse.ArgumentParser:
    """The ``report`` stage's options, with ``description`` as the ``--help`` text."""
    p = stage_parser("sb3_avt.report", description)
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


def run(
    parser: argparse.ArgumentParser, args: argparse.Namespace, argv: list[str] | None = None
) -> CollectedResults:
    """Check the parsed ``args`` (``parser.error`` on a bad one, before any work) and run the stage."""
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
