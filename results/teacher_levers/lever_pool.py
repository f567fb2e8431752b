"""The starting pool of an issue-14 lever: a copy of ``zoo/meta`` without its student and its meta
trackers (all of them, or only those after ``--meta-until STEP``), written next to DEST and renamed
into place once complete.

    python results/teacher_levers/lever_pool.py runs/lever_NAME/pool                      # run_lever.sh
    python results/teacher_levers/lever_pool.py runs/lever_NAME/pool --meta-until 6000000 # continue_teacher.sh
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from sb3_avt.pool.zoo import Zoo


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dest", type=Path, help="the pool to write (must not exist)")
    parser.add_argument("--source", default="zoo/meta", type=Path)
    parser.add_argument("--meta-until", type=int, default=None, help="keep meta trackers up to this step")
    args = parser.parse_args(argv)
    if args.dest.exists():
        parser.error(f"{args.dest} exists; choose another lever name")
    tmp = args.dest.with_name(args.dest.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(args.source, tmp)
    pool = Zoo.open(tmp)
    for entry in pool.entries("tracker"):
        meta = entry.metrics.get("meta_tracker") and (args.meta_until is None or entry.step > args.meta_until)
        if meta or entry.metrics.get("student"):
            pool.remove("tracker", entry.step, run=entry.run)
    start = pool.latest("tracker").step
    tmp.rename(args.dest)
    print("fine-tuning starts from tracker step", start)


if __name__ == "__main__":
    main()
