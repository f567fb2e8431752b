"""The ``compare`` stage: two results files side by side, each difference with its standard error.

:func:`make_parser` declares its options; :func:`run` reads both files (before printing anything),
prints the table and writes it to ``--out`` if given. ``python -m sb3_avt.compare`` only parses and
calls these.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sb3_avt.common.cli import output_file, stage_parser
from sb3_avt.common.config_io import write_atomic
from sb3_avt.reporting.difference import METRICS, difference_markdown, differences
from sb3_avt.reporting.results_readme import read_measured


def make_parser(description: str = __doc__) -> argparse.ArgumentParser:
    """The ``compare`` stage's options, with ``description`` as the ``--help`` text."""
    p = stage_parser("sb3_avt.compare", description)
    p.add_argument("a", type=Path, help="a results file of evaluate or evaluate_meta (A)")
    p.add_argument("b", type=Path, help="the results file to compare it with (B)")
    p.add_argument(
        "--metrics", nargs="+", default=["AR", "SR"], choices=METRICS, help="what to compare (default: AR SR)"
    )
    p.add_argument("--labels", nargs=2, default=["A", "B"], metavar=("A", "B"), help="column labels")
    p.add_argument("--out", type=output_file, help="also write the table (Markdown) to this file")
    return p


def run(parser: argparse.ArgumentParser, args: argparse.Namespace, argv: list[str] | None = None) -> str:
    """Check the parsed ``args`` (``parser.error`` on a bad one, before any output) and run the stage."""
    rows = {}
    for side in ("a", "b"):
        path = getattr(args, side)
        try:
            rows[side] = read_measured(path)
        except FileNotFoundError:
            parser.error(f"{side.upper()} {path}: no such file")
        except (OSError, ValueError, KeyError, TypeError) as e:
            parser.error(f"{side.upper()}: {e}")  # the message names the file
    try:
        found = differences(rows["a"], rows["b"], args.metrics)
    except ValueError as e:
        parser.error(str(e))
    text = difference_markdown(found, *args.labels)
    print(text)
    if args.out is not None:
        write_atomic(args.out, text + "\n")
    return text
