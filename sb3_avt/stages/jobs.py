"""A list of stage runs (training, then evaluating what it trained) run one after another here or as
Ray tasks on a cluster, each with its log, exit status and cost recorded (``python -m sb3_avt.jobs``).

A jobs file (YAML) lists the runs; each is one ``python -m sb3_avt.<stage> ARGS`` in its own
process, so a job is exactly the command a user would type, with its own run folder and outputs::

    jobs:
      - {name: no_teacher, stage: train_baseline, args: [--method, no_teacher, --preset, cpu], cpus: 2}
      - name: no_teacher_rows
        stage: evaluate_tracker
        args: [--zoo, zoo/baselines_cpu/no_teacher, --tracker, latest, --out, results/ablations_cpu]
        after: [no_teacher]

``after`` names earlier jobs that must have succeeded first (a job after a failed or skipped one
is skipped); ``cpus`` is what the job holds (on Ray, its task's ``num_cpus``; give a stage's
torch threads). With the ``local`` backend the jobs run in the file's order; with ``ray`` every job
is a task submitted at once, each waiting for those it comes after, so independent runs (the
ablations, the baselines) run side by side on as many nodes as the cluster has. The paths in a
job's arguments are relative to the folder the runner was started in, which must be one every node
sees (the pools and results as for the Ray samplers), and every node needs the package installed
at the same interpreter path (a job runs ``sys.executable -m sb3_avt.<stage>``). A stage that runs Ray work itself
(``--backend ray``) should not be a job: it would need CPUs beside the one its task holds.

The runner writes ``<logs>/<name>.log`` (the job's standard output and error) and ``jobs.json``
(each job's status, exit code, wall and CPU seconds, command), atomically after every job. An
existing ``jobs.json`` is never replaced: ``resume`` reruns only the jobs that did not succeed
(their logs get an attempt number), and refuses a jobs file that differs from the recorded one.
"""

from __future__ import annotations

import json
import os
import re
import resource
import shlex
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

from sb3_avt.common.config_io import build, to_dict, write_atomic
from sb3_avt.common.ray_setup import import_ray, start_ray
from sb3_avt.reporting.tables import markdown_table

#: The stages a job may run (``python -m sb3_avt.<stage>``): an allow-list, nothing else is started.
STAGES = (
    "train_meta",
    "finetune_tracker",
    "distill",
    "train_baseline",
    "evaluate",
    "evaluate_meta",
    "evaluate_baselines",
    "evaluate_tracker",
    "adversarial_test",
    "seeing",
    "baselines.tune",
    "report",
)
BACKENDS = ("local", "ray")
RESULTS = "jobs.json"
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")


@dataclass(frozen=True)
class Job:
    """One stage run: ``python -m sb3_avt.<stage> *args``, holding ``cpus`` CPUs, after ``after``.

    ``retry_args`` are added when the job is run again (``resume``), e.g. ``[--resume]`` so that an
    interrupted training stage continues from its last checkpoint instead of refusing its run folder.
    """

    name: str
    stage: str
    args: tuple[str, ...] = ()
    cpus: int = 1
    after: tuple[str, ...] = ()
    retry_args: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ValueError(
                f"job name {self.name!r} invalid; valid: letters, digits, '_', '.', '-' (a file name)"
            )
        if self.stage not in STAGES:
            raise ValueError(f"job {self.name}: stage {self.stage!r} unknown; valid: {list(STAGES)}")
        if isinstance(self.cpus, bool) or not isinstance(self.cpus, int) or self.cpus < 1:
            raise ValueError(f"job {self.name}: cpus={self.cpus!r} invalid; valid: an int >= 1")

    def command(self, attempt: int = 1) -> list[str]:
        """The job's command line at its ``attempt``-th run, with this interpreter."""
        retry = self.retry_args if attempt > 1 else ()
        return [sys.executable, "-m", f"sb3_avt.{self.stage}", *self.args, *retry]


@dataclass(frozen=True)
class JobsConfig:
    """The jobs of one file, in order; ``after`` may name only earlier jobs (so there is no cycle)."""

    jobs: tuple[Job, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        if not self.jobs:
            raise ValueError("jobs: empty; valid: a list of at least one job")
        seen: set[str] = set()
        for job in self.jobs:
            if job.name in seen:
                raise ValueError(f"job name {job.name!r} is used twice; valid: a distinct name per job")
            unknown = [a for a in job.after if a not in seen]
            if unknown:
                raise ValueError(
                    f"job {job.name}: after={list(job.after)} names {unknown[0]!r}, which is not an "
                    f"earlier job; valid: {sorted(seen) or 'none (it is the first job)'}"
                )
            seen.add(job.name)

    def without(self, names: Sequence[str]) -> JobsConfig:
        """These jobs, less ``names`` (done elsewhere: the jobs that come after them no longer wait).

        Raises:
            ValueError: a name that is not a job, or every job left out.
        """
        known = [j.name for j in self.jobs]
        bad = [n for n in names if n not in known]
        if bad:
            raise ValueError(f"--skip {bad[0]!r}: not a job of the file; valid: {known}")
        kept = [
            Job(j.name, j.stage, j.args, j.cpus, tuple(a for a in j.after if a not in names), j.retry_args)
            for j in self.jobs
            if j.name not in names
        ]
        return JobsConfig(tuple(kept))

    @classmethod
    def load(cls, path: str | Path) -> JobsConfig:
        """The jobs of a YAML file; ``ValueError`` naming what is wrong."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"jobs file {path}: no such file")
        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError as e:
            raise ValueError(f"jobs file {path}: not YAML ({' '.join(str(e).split())})") from None
        if not isinstance(data, dict) or not isinstance(data.get("jobs"), list):
            raise ValueError(f"jobs file {path}: valid: a mapping with a list 'jobs'")
        jobs = []
        for k, item in enumerate(data["jobs"]):
            if not isinstance(item, dict):
                raise ValueError(f"jobs[{k}]: {item!r} invalid; valid: a mapping (name, stage, args, ...)")
            jobs.append(build(Job, item, where=f"jobs[{k}]"))
        unknown = sorted(set(data) - {"jobs"})
        if unknown:
            raise ValueError(f"jobs file {path}: unknown keys {unknown}; valid: ['jobs']")
        return cls(tuple(jobs))


@dataclass
class JobResult:
    """What one job did: ``status`` ``ok``, ``failed`` (non-zero exit) or ``skipped`` (after a job
    that did not succeed)."""

    name: str
    status: str
    returncode: int | None = None
    wall_s: float = 0.0
    cpu_s: float = 0.0
    log: str | None = None
    command: list[str] = field(default_factory=list)
    attempt: int = 1


def run_job(job: Job, cwd: str, log: str, attempt: int = 1) -> JobResult:
    """Run one job to its end in ``cwd``, its output to ``log``; the CPU seconds are its process
    tree's (``RUSAGE_CHILDREN``; this process runs one job at a time)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    began = time.perf_counter()
    Path(log).parent.mkdir(parents=True, exist_ok=True)
    command = job.command(attempt)
    with open(log, "x") as out:  # never over another attempt's log
        out.write(f"$ {shlex.join(command)}\n")
        out.flush()
        code = subprocess.call(
            command, cwd=cwd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL
        )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    status = "ok" if code == 0 else "failed"
    return JobResult(job.name, status, code, time.perf_counter() - began, cpu, log, command, attempt)


def default_logs(file: str | Path) -> Path:
    """``runs/jobs/<file's stem>``, the logs folder of a jobs file run without ``--logs``.

    Raises:
        ValueError: the stem cannot name a folder inside ``runs/jobs`` (e.g. ``...yaml``'s ``..``).
    """
    stem = Path(file).stem
    if not _NAME.match(stem):
        raise ValueError(
            f"jobs file {file}: its name {stem!r} cannot name a logs folder in runs/jobs; valid: a file "
            "name starting with a letter or digit (letters, digits, '_', '.', '-'), or --logs FOLDER"
        )
    return Path("runs/jobs") / stem


def _recorded(path: Path, config: JobsConfig) -> list[JobResult]:
    """The results an existing ``jobs.json`` records for the jobs of ``config``.

    Raises:
        ValueError: in one line: the file is unreadable, not of this runner, or of other jobs.
    """
    try:
        saved = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise ValueError(f"{path} is unreadable ({e}); valid: a jobs.json this runner wrote") from None
    if not isinstance(saved, dict) or not isinstance(saved.get("results"), list):
        raise ValueError(
            f"{path}: valid: a JSON object with a list 'results' (a jobs.json this runner wrote)"
        )
    if saved.get("jobs") != to_dict(config)["jobs"]:
        raise ValueError(f"{path} records other jobs than this file; valid: the same jobs file")
    try:
        return [build(JobResult, r, where=f"{path}: results[{k}]") for k, r in enumerate(saved["results"])]
    except (TypeError, ValueError) as e:
        raise ValueError(
            f"{path}: {' '.join(str(e).split())}; valid: a jobs.json this runner wrote"
        ) from None


def _ray_job(job: dict, cwd: str, log: str, attempt: int, *upstream: dict) -> dict:
    blocked = [u["name"] for u in upstream if u["status"] != "ok"]
    if blocked:
        return asdict(JobResult(job["name"], "skipped", attempt=attempt))
    return asdict(run_job(build(Job, job), cwd, log, attempt))


class JobRunner:
    """Runs a :class:`JobsConfig`, recording every job in ``<logs>/jobs.json``.

    Args:
        config: the jobs.
        logs: the folder of the logs and ``jobs.json``.
        backend: ``local`` (in order, here) or ``ray`` (Ray tasks, all submitted at once).
        address: the Ray cluster to join (``None``: ``RAY_ADDRESS``, else a local instance).
        resume: rerun the jobs of an existing ``jobs.json`` that did not succeed.

    Raises:
        ValueError: a bad backend; an existing ``jobs.json`` without ``resume``, or one of other jobs.
        ImportError: the ``ray`` backend without Ray installed (the message says how to install it).
    """

    def __init__(
        self,
        config: JobsConfig,
        logs: str | Path,
        backend: str = "local",
        address: str | None = None,
        resume: bool = False,
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend={backend!r} invalid; valid: {list(BACKENDS)}")
        self.config, self.logs, self.backend, self.address = config, Path(logs), backend, address
        self.ray = import_ray("--backend ray") if backend == "ray" else None
        self.cwd = os.getcwd()
        path = self.logs / RESULTS
        self.done: dict[str, JobResult] = {}
        self.attempts: dict[str, int] = {}
        if path.exists():
            if not resume:
                raise ValueError(f"{path} exists (another run's); valid: --resume, or another --logs folder")
            for result in _recorded(path, config):
                self.attempts[result.name] = result.attempt
                if result.status == "ok":
                    self.done[result.name] = result
        elif resume:
            raise ValueError(f"--resume: no {path}; valid: a --logs folder of an earlier run")
        self.results: dict[str, JobResult] = dict(self.done)

    def _log(self, job: Job) -> tuple[str, int]:
        attempt = self.attempts.get(job.name, 0) + 1
        suffix = "" if attempt == 1 else f".{attempt}"
        return (self.logs / f"{job.name}{suffix}.log").resolve().as_posix(), attempt

    def _save(self) -> None:
        order = [j.name for j in self.config.jobs]
        payload = {
            "format_version": 1,
            "backend": self.backend,
            "cwd": self.cwd,
            "jobs": to_dict(self.config)["jobs"],
            "results": [asdict(self.results[n]) for n in order if n in self.results],
        }
        self.logs.mkdir(parents=True, exist_ok=True)
        write_atomic(self.logs / RESULTS, json.dumps(payload, indent=2) + "\n")

    def run(self, on_result: Callable[[JobResult], None] | None = None) -> list[JobResult]:
        """Run every job not yet done; returns the results in the file's order."""
        self.logs.mkdir(parents=True, exist_ok=True)
        runs = self._ray() if self.backend == "ray" else self._local()
        for result in runs:
            self.results[result.name] = result
            self._save()
            if on_result is not None:
                on_result(result)
        return [self.results[j.name] for j in self.config.jobs]

    def _local(self) -> Iterator[JobResult]:
        for job in self.config.jobs:
            if job.name in self.done:
                continue
            log, attempt = self._log(job)
            if any(self.results.get(a) is None or self.results[a].status != "ok" for a in job.after):
                yield JobResult(job.name, "skipped", attempt=attempt)
            else:
                yield run_job(job, self.cwd, log, attempt)

    def _ray(self) -> Iterator[JobResult]:
        ray = self.ray
        started = start_ray(ray, self.address)
        try:
            total = ray.cluster_resources().get("CPU", 0)
            big = [j.name for j in self.config.jobs if j.name not in self.done and j.cpus > total]
            if big:  # its task would wait for ever
                raise ValueError(f"jobs {big} need more cpus than the Ray cluster has ({total:g})")
            refs: dict[str, Any] = {}
            names: dict[Any, str] = {}
            task = ray.remote(max_retries=0)(_ray_job)  # one remote function; each job sets its CPUs
            for job in self.config.jobs:
                if job.name in self.done:
                    refs[job.name] = ray.put(asdict(self.done[job.name]))
                    continue
                log, attempt = self._log(job)
                ref = task.options(num_cpus=job.cpus).remote(
                    asdict(job), self.cwd, log, attempt, *(refs[a] for a in job.after)
                )
                refs[job.name] = ref
                names[ref] = job.name
            pending = list(names)
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                yield JobResult(**ray.get(ready[0]))
        finally:
            if started:
                ray.shutdown()


def summary(results: Sequence[JobResult]) -> str:
    """The results as a Markdown table (job, status, exit code, wall and CPU minutes, log)."""
    rows = [
        [
            r.name,
            r.status,
            "" if r.returncode is None else str(r.returncode),
            f"{r.wall_s / 60:.1f}",
            f"{r.cpu_s / 60:.1f}",
            r.log or "",
        ]
        for r in results
    ]
    return markdown_table(["job", "status", "exit", "wall min", "CPU min", "log"], rows)


__all__ = [
    "BACKENDS",
    "RESULTS",
    "STAGES",
    "Job",
    "JobResult",
    "JobRunner",
    "JobsConfig",
    "default_logs",
    "run_job",
    "summary",
]
