"""Thin a pool out for keeping in the repository: keep snapshots at multiples of a step.

    python scripts/prune_zoo.py zoo/meta --every 250000 --tracker-every 1000000

Keeps target and distractor snapshots whose step is a multiple of ``--every``, tracker snapshots
at multiples of ``--tracker-every``, and always the fine-tuned meta tracker; verifies the pool
first (a pool with a bad entry is refused, nothing removed), then removes the rest through the zoo
(manifest first, then files; a file that a kept entry lists too stays).
"""

from __future__ import annotations

import argparse

from sb3_avt.common.cli import positive_int
from sb3_avt.pool.zoo import ROLES, Zoo


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("zoo", help="pool folder")
    parser.add_argument(
        "--every",
        type=positive_int,
        required=True,
        help="keep target/distractor steps that are multiples of this",
    )
    parser.add_argument(
        "--tracker-every",
        type=positive_int,
        required=True,
        help="keep tracker steps that are multiples of this",
    )
    args = parser.parse_args(argv)
    try:
        zoo = Zoo.open(args.zoo)
        zoo.verify()
    except ValueError as e:  # ZooError: no pool, or a bad entry
        parser.error(f"{e}; nothing removed")
    dropped = [
        e
        for e in zoo.entries()
        if not e.metrics.get("meta_tracker")
        and e.step % (args.tracker_every if e.role == "tracker" else args.every)
    ]
    for entry in dropped:
        zoo.remove(entry.role, entry.step)
    print(
        f"removed {len(dropped)} entries; kept {len(zoo.entries())}: "
        + ", ".join(f"{r} {[e.step for e in zoo.entries(r)]}" for r in ROLES)
    )


if __name__ == "__main__":
    main()
