"""Run a list of stage runs from a YAML file, one after another here or as Ray tasks on a cluster.

    python -m sb3_avt.jobs experiments/issue18_cpu.yaml                      # one after another
    python -m sb3_avt.jobs experiments/issue18_cpu.yaml --backend ray --ray-address HEAD:6379
    python -m sb3_avt.jobs experiments/issue18_cpu.yaml --resume             # rerun what did not succeed
    python -m sb3_avt.jobs experiments/issue18_cpu.yaml --skip no_teacher no_teacher_rows   # done already

Each job is one ``python -m sb3_avt.<stage> ARGS`` (:mod:`sb3_avt.stages.jobs` describes the file);
its output goes to ``<logs>/<job>.log`` and every job's status, exit code, wall and CPU seconds to
``<logs>/jobs.json`` (default ``--logs``: ``runs/jobs/<file's stem>``).
"""

from __future__ import annotations

import sys
from pathlib import Path

from sb3_avt.common.cli import add_backend_arguments, stage_parser
from sb3_avt.stages.jobs import JobRunner, JobsConfig, default_logs, summary


def main(argv: list[str] | None = None) -> list:
    p = stage_parser("sb3_avt.jobs", __doc__)
    p.add_argument("file", type=Path, help="the jobs file (YAML)")
    p.add_argument("--logs", type=Path, help="logs and jobs.json (default: runs/jobs/<file's stem>)")
    p.add_argument("--resume", action="store_true", help="rerun the jobs of --logs that did not succeed")
    p.add_argument(
        "--skip", nargs="+", default=[], metavar="JOB", help="leave out these jobs (done elsewhere)"
    )
    add_backend_arguments(p, "jobs (each holding its cpus)")
    args = p.parse_args(argv)
    try:
        config = JobsConfig.load(args.file).without(args.skip)
        runner = JobRunner(
            config,
            args.logs or default_logs(args.file),
            args.backend,
            args.ray_address,
            args.resume,
        )
    except (ValueError, ImportError) as e:
        p.error(str(e))
    try:
        results = runner.run(lambda r: print(f"{r.name}: {r.status} ({r.wall_s / 60:.1f} min)", flush=True))
    except ValueError as e:  # a job needing more cpus than the cluster has, before any job starts
        p.error(str(e))
    print(summary(results))
    if any(r.status != "ok" for r in results):
        sys.exit(1)
    return results


if __name__ == "__main__":
    main()
