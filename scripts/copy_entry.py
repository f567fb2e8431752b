"""Ship one checkpoint from a scratch pool into another pool, byte for byte (``Zoo.copy_from``).

    python scripts/copy_entry.py runs/lever_navgames4_2m/pool zoo/meta --role tracker --step 4000000

The entry keeps its file, sha256, run id, metrics and config; a step the destination already lists
is refused. Both are checked first (the destination's entries and this one, as ``Zoo.verify`` does);
on refusal nothing is written. Used to ship a fine-tuned meta tracker trained into a copy of ``zoo/meta`` (issue 14).
"""

from __future__ import annotations

import argparse
import sys

from sb3_avt.pool.zoo import ROLES, Zoo


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("source", help="the pool holding the entry")
    parser.add_argument("dest", help="the pool to list it in")
    parser.add_argument("--role", required=True, choices=ROLES)
    parser.add_argument("--step", required=True, type=int)
    args = parser.parse_args(argv)
    try:
        source, dest = Zoo.open(args.source), Zoo.open(args.dest)
        entry = source.get(args.role, args.step)
        dest.verify()  # a sound destination, before anything is added to it
        copied = dest.copy_from(source, entry)  # checks the entry as verify() does, then writes
    except ValueError as e:  # ZooError: no pool, no such entry, already listed, corrupt, refused class
        parser.error(str(e))
    print(
        f"{dest.root}/{copied.file}: {copied.role} at step {copied.step}, run {copied.run or '?'}",
        file=sys.stdout,
    )


if __name__ == "__main__":
    main()
