"""Thin a pool out for keeping in the repository: keep snapshots at multiples of a step.

    python scripts/prune_zoo.py zoo/meta --every 250000 --tracker-every 1000000

Keeps target and distractor snapshots whose step is a multiple of ``--every``, tracker snapshots
at multiples of ``--tracker-every``, and always the fine-tuned meta tracker; removes the rest
through the zoo (manifest first, then files), then verifies the pool.
"""

from __future__ import annotations

import argparse

from sb3_avt.pool.zoo import Zoo


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("zoo", help="pool folder")
    parser.add_argument(
        "--every", type=int, required=True, help="keep target/distractor steps that are multiples of this"
    )
    parser.add_argument(
        "--tracker-every", type=int, required=True, help="keep tracker steps that are multiples of this"
    )
    args = parser.parse_args()
    zoo = Zoo.open(args.zoo)
    removed = 0
    for entry in zoo.entries():
        every = args.tracker_every if entry.role == "tracker" else args.every
        if entry.metrics.get("meta_tracker") or entry.step % every == 0:
            continue
        zoo.remove(entry.role, entry.step)
        removed += 1
    zoo.verify()
    print(
        f"removed {removed} entries; kept {len(zoo.entries())}: "
        + ", ".join(f"{r} {[e.step for e in zoo.entries(r)]}" for r in ("tracker", "target", "distractor"))
    )


if __name__ == "__main__":
    main()
