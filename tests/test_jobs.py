"""Stage runs from a jobs file, in order here or as Ray tasks (``python -m sb3_avt.jobs``)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from sb3_avt.jobs import main
from sb3_avt.stages.jobs import Job, JobRunner, JobsConfig

EVAL = [
    "--tracker",
    "follower",
    "--settings",
    "nav-0",
    "--episodes",
    "1",
    "--max-steps",
    "5",
    "--no-progress",
]


def _file(tmp_path: Path, jobs: list[dict]) -> Path:
    path = tmp_path / "jobs.yaml"
    path.write_text(yaml.safe_dump({"jobs": jobs}))
    return path


def _jobs(out: Path) -> list[dict]:
    return [
        {"name": "first", "stage": "evaluate", "args": [*EVAL, "--out", str(out / "first.json")]},
        {
            "name": "bad",
            "stage": "evaluate",
            "args": [*EVAL, "--settings", "nav-9"],
            "retry_args": ["--seed", "3"],
        },
        {"name": "after_bad", "stage": "evaluate", "args": EVAL, "after": ["bad"]},
        {"name": "after_first", "stage": "evaluate", "args": [*EVAL, "--seed", "7"], "after": ["first"]},
    ]


def _check(results: list, logs: Path, out: Path) -> None:
    status = {r.name: r.status for r in results}
    assert status == {"first": "ok", "bad": "failed", "after_bad": "skipped", "after_first": "ok"}
    assert [r.name for r in results] == ["first", "bad", "after_bad", "after_first"]
    bad = next(r for r in results if r.name == "bad")
    assert bad.returncode == 2 and "nav-9" in Path(bad.log).read_text()  # the stage's own one-line error
    assert json.loads((out / "first.json").read_text())  # the job wrote its output where it was told
    saved = json.loads((logs / "jobs.json").read_text())
    assert [r["status"] for r in saved["results"]] == ["ok", "failed", "skipped", "ok"]
    assert all(r["wall_s"] > 0 and r["cpu_s"] > 0 for r in saved["results"] if r["status"] != "skipped")


def test_jobs_run_in_order_a_failure_skips_what_comes_after_it(tmp_path: Path) -> None:
    out, logs = tmp_path / "out", tmp_path / "logs"
    path = _file(tmp_path, _jobs(out))
    with pytest.raises(SystemExit) as done:  # a job failed: exit 1, after the summary
        main([str(path), "--logs", str(logs)])
    assert done.value.code == 1
    results = JobRunner(JobsConfig.load(path), logs, resume=True).results.values()
    assert {r.name for r in results} == {"first", "after_first"}  # what resume would keep
    config = JobsConfig.load(path)
    runner = JobRunner(config, logs, resume=True)  # reruns bad (still failing) and after_bad
    rerun = runner.run()
    _check(rerun, logs, out)
    bad = next(r for r in rerun if r.name == "bad")
    assert bad.log.endswith("bad.2.log") and bad.attempt == 2  # the first log is kept
    assert bad.command[-2:] == ["--seed", "3"]  # retry_args added on a rerun only
    assert (logs / "bad.log").is_file()
    with pytest.raises(ValueError, match="exists .another run's.; valid: --resume"):
        JobRunner(config, logs)
    other = JobsConfig((Job("only", "evaluate", tuple(EVAL)),))
    with pytest.raises(ValueError, match="records other jobs"):
        JobRunner(other, logs, resume=True)


def test_jobs_as_ray_tasks_record_the_same_and_leave_no_ray_behind(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray")
    out, logs = tmp_path / "out", tmp_path / "logs"
    results = JobRunner(JobsConfig.load(_file(tmp_path, _jobs(out))), logs, backend="ray").run()
    _check(results, logs, out)
    assert json.loads((logs / "jobs.json").read_text())["backend"] == "ray"
    assert not ray.is_initialized()
    huge = JobsConfig((Job("huge", "evaluate", tuple(EVAL), cpus=10_000),))
    with pytest.raises(ValueError, match=r"jobs \['huge'\] need more cpus than the Ray cluster has"):
        JobRunner(huge, tmp_path / "huge", backend="ray").run()
    assert not ray.is_initialized()


@pytest.mark.parametrize(
    ("jobs", "message"),
    [
        ([{"name": "a", "stage": "rm"}], "stage 'rm' unknown; valid: ['train_meta'"),
        ([{"name": "../a", "stage": "evaluate"}], "job name '../a' invalid"),
        ([{"name": "a", "stage": "evaluate", "cpus": 0}], "cpus=0 invalid; valid: an int >= 1"),
        ([{"name": "a", "stage": "evaluate", "after": ["b"]}], "names 'b', which is not an earlier job"),
        ([{"name": "a", "stage": "evaluate"}] * 2, "job name 'a' is used twice"),
        ([{"name": "a", "stage": "evaluate", "argv": []}], "unknown keys ['argv']"),
        ([], "jobs: empty"),
    ],
)
def test_a_bad_jobs_file_is_refused_in_one_line_before_any_job(tmp_path, capsys, jobs, message) -> None:
    with pytest.raises(SystemExit) as done:
        main([str(_file(tmp_path, jobs)), "--logs", str(tmp_path / "logs")])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert message in err, err
    assert not (tmp_path / "logs").exists()


def test_the_stages_a_job_may_run_are_the_console_scripts_stages() -> None:
    from sb3_avt import console
    from sb3_avt.stages.jobs import STAGES

    assert set(STAGES) == set(console.STAGES) - {
        "jobs",  # jobs do not start jobs
        "demo",  # a video for a person, not a run
        "curves",  # a picture of finished runs
        "compare",  # a printed comparison of finished runs
    }


def test_skipped_jobs_are_left_out_and_no_longer_waited_for(tmp_path: Path) -> None:
    config = JobsConfig.load(_file(tmp_path, _jobs(tmp_path / "out")))
    kept = config.without(["first", "bad"])
    assert [j.name for j in kept.jobs] == ["after_bad", "after_first"] and all(not j.after for j in kept.jobs)
    with pytest.raises(ValueError, match="--skip 'nope': not a job of the file"):
        config.without(["nope"])
    with pytest.raises(ValueError, match="jobs: empty"):
        config.without([j.name for j in config.jobs])
