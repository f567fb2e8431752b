"""Entry points at the command line: a bad value is one ``error:`` line and exit 2 before any work;
Ctrl-C during training checkpoints, prints the command that resumes, and exits 130."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sb3_avt.common.cli import INTERRUPTED, resume_command, run_and_close


def _one_error_line(err: str, prog: str) -> str:
    """The argparse error line of ``err``, checked to be the only line besides the usage."""
    lines = err.strip().splitlines()
    assert "Traceback" not in err
    assert lines[-1].startswith(f"{prog}: error: "), err
    assert [line for line in lines if not line.startswith(("usage:", " "))] == [lines[-1]], err
    return lines[-1]


def _sets(**overrides: object) -> list[str]:
    return [a for k, v in overrides.items() for a in ("--set", f"{k}={v}")]


# (entry point, arguments, what the error line names); {tmp} is a fresh folder, {missing} is not there
BAD_VALUES = [
    ("train_meta", ["--set", "total_steps=abc"], "unknown key 'total_steps'; valid: ["),
    ("train_meta", ["--set", "selfplay.total_interactions=abc"], "expected an int, got 'abc'"),
    ("train_meta", ["--set", "selfplay.num_games=[1"], "'[1' is not a YAML value"),
    ("train_meta", ["--set", "threads=0"], "threads=0 invalid; valid: a positive int"),
    ("train_meta", ["--set", "game.max_steps=0"], "max_steps=0 invalid; valid: a positive int"),
    ("train_meta", ["--preset", "huge"], "unknown preset 'huge'"),
    ("finetune_tracker", ["--set", "threads=0"], "threads=0 invalid"),
    ("finetune_tracker", _sets(zoo="{missing}", run_dir="{tmp}/run"), "{missing}"),
    ("distill", ["--set", "total_steps=abc"], "config.total_steps: expected an int, got 'abc'"),
    ("distill", ["--set", "total_steps=["], "'[' is not a YAML value"),
    ("distill", ["--set", "bogus=1"], "unknown key 'bogus'; valid: ["),
    ("train_baseline", ["--set", "image_size=5"], "image_size=5"),
    ("train_baseline", ["--set", "threads=0"], "threads=0 invalid"),
    ("train_baseline", ["--set", "nokey"], "override 'nokey' must look like key.sub=value"),
    ("evaluate", ["--image-size", "5"], "argument --image-size: '5' invalid; valid: an int in 32..512"),
    ("evaluate", ["--image-size", "big"], "argument --image-size: 'big' invalid"),
    ("evaluate", ["--max-steps", "0"], "argument --max-steps: '0' invalid; valid: a positive int"),
    ("evaluate", ["--threads", "0"], "argument --threads: '0' invalid; valid: a positive int"),
    ("evaluate", ["--episodes", "0"], "argument --episodes: '0' invalid"),
    ("evaluate_meta", ["--threads", "0"], "argument --threads: '0' invalid"),
    ("evaluate_meta", ["--curriculum-points", "0"], "argument --curriculum-points: '0' invalid"),
    ("evaluate_tracker", ["--threads", "0"], "argument --threads: '0' invalid"),
    ("evaluate_tracker", ["--max-steps", "0"], "argument --max-steps: '0' invalid; valid: a positive int"),
    (
        "evaluate_baselines",
        ["--tracker", "kcf", "--max-steps", "0"],
        "argument --max-steps: '0' invalid; valid: a positive int",
    ),
    ("evaluate_meta", ["--collision", "walls"], "argument --collision: invalid choice: 'walls'"),
    ("evaluate_baselines", ["--videos-per-kind", "-1"], "'-1' invalid; valid: an int >= 0"),
    ("adversarial_test", ["--set", "interactions=abc", "--out", "{tmp}/out"], "expected an int, got 'abc'"),
    ("adversarial_test", ["--set", "interactions=[", "--out", "{tmp}/out"], "is not a YAML value"),
    ("report", ["--method", "nonsense"], "--method 'nonsense': valid: FILE=KEY"),
]
# every stage that reads a pool refuses one that is not there (issue 42: never a silent fallback)
NO_POOL = "no pool at {missing} (no manifest.json there); valid: a pool folder holding manifest.json"
BAD_VALUES += [
    (stage, ["--zoo", "{missing}", "--out", "{tmp}/out"], NO_POOL)
    for stage in ("demo", "evaluate", "evaluate_meta", "evaluate_tracker", "adversarial_test")
] + [
    ("distill", _sets(zoo="{missing}", run_dir="{tmp}/run"), "no pool at {missing}"),
    (
        "train_baseline",
        ["--method", "no_teacher", *_sets(zoo="{missing}", runs_root="{tmp}/run", pools_root="{tmp}/pools")],
        "no pool at {missing}",
    ),
]


@pytest.mark.parametrize(
    ("entry", "args", "names"), BAD_VALUES, ids=[f"{e} {' '.join(a)}" for e, a, _ in BAD_VALUES]
)
def test_bad_value_is_one_error_line_and_exit_2(entry, args, names, tmp_path, capsys):
    fill = {"tmp": str(tmp_path), "missing": str(tmp_path / "missing")}
    args = [a.format(**fill) for a in args]
    module = "sb3_avt.distill.__main__" if entry == "distill" else f"sb3_avt.{entry}"
    main = importlib.import_module(module).main
    with pytest.raises(SystemExit) as exit_info:
        main(args if entry in ("report", "demo") else [*args, "--no-progress"])
    assert exit_info.value.code == 2
    line = _one_error_line(capsys.readouterr().err, f"python -m sb3_avt.{entry}")
    assert names.format(**fill) in line
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # refused before any work started


def test_a_bad_override_at_the_shell_prints_no_traceback(tmp_path):
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, "-m", "sb3_avt.train_meta", "--set", "total_steps=abc"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=120,
    )
    assert done.returncode == 2
    # PyBullet's C library prints its build time on import, a banner and no error of ours.
    err = "\n".join(line for line in done.stderr.splitlines() if not line.startswith("pybullet build time:"))
    line = _one_error_line(err, "python -m sb3_avt.train_meta")
    assert "unknown key 'total_steps'" in line and not any(tmp_path.iterdir())


def test_resume_command_adds_resume_once():
    assert resume_command("sb3_avt.distill", ["--set", "run_dir=my runs"]) == (
        "python -m sb3_avt.distill --set 'run_dir=my runs' --resume"
    )
    assert resume_command("sb3_avt.distill", ["--resume"]) == "python -m sb3_avt.distill --resume"


class _Runner:
    def __init__(self, checkpoint: bool = True) -> None:
        self.calls: list[str] = []
        self.run_dir = Path("runs/x")
        if checkpoint:
            self.checkpoint = lambda: self.calls.append("checkpoint")

    def run(self) -> None:
        self.calls.append("run")
        raise KeyboardInterrupt

    def close(self) -> None:
        self.calls.append("close")


def test_ctrl_c_checkpoints_before_closing_and_exits_130(capsys):
    runner = _Runner()
    with pytest.raises(SystemExit) as exit_info:
        run_and_close(runner, resume_with="python -m sb3_avt.x --resume")
    assert exit_info.value.code == INTERRUPTED == 130
    assert runner.calls == ["run", "checkpoint", "close"]
    err = capsys.readouterr().err
    assert err == "interrupted: checkpoint saved in runs/x; resume with: python -m sb3_avt.x --resume\n"
    bare = _Runner(checkpoint=False)
    with pytest.raises(SystemExit):
        run_and_close(bare)
    assert bare.calls == ["run", "close"] and "no checkpoint to save" in capsys.readouterr().err


def test_sigterm_checkpoints_like_ctrl_c_even_with_sigint_ignored(capsys):
    import os
    import signal

    class _Killed(_Runner):
        def run(self) -> None:
            self.calls.append("run")
            os.kill(os.getpid(), signal.SIGTERM)  # a scheduler's stop, delivered to this process
            time.sleep(5)  # not reached: the handler raises first
            self.calls.append("not interrupted")

    before = signal.signal(signal.SIGINT, signal.SIG_IGN)  # as `nohup cmd &` in a script leaves it
    term = signal.getsignal(signal.SIGTERM)  # SIG_DFL, or what an earlier test's library put there (Ray)
    try:
        runner = _Killed()
        with pytest.raises(SystemExit) as exit_info:
            run_and_close(runner)
        assert exit_info.value.code == INTERRUPTED and runner.calls == ["run", "checkpoint", "close"]
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN  # handlers restored
        assert signal.getsignal(signal.SIGTERM) is term
    finally:
        signal.signal(signal.SIGINT, before)
    assert "interrupted: checkpoint saved" in capsys.readouterr().err


def _interrupted(capsys, main, args: list[str]) -> str:
    """Run ``main(args)``, expect Ctrl-C's exit 130; returns the resume command it printed."""
    with pytest.raises(SystemExit) as exit_info:
        main(args)
    assert exit_info.value.code == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.startswith("interrupted:")]
    assert len(lines) == 1 and "checkpoint saved in" in lines[0], err
    return lines[0].split("; resume with: ", 1)[1]


def test_ctrl_c_in_self_play_saves_what_the_last_snapshot_missed(tmp_path, monkeypatch, capsys):
    from sb3_avt.selfplay.trainer import AlternatingSelfPlay
    from sb3_avt.train_meta import main

    overrides = {
        "run_dir": tmp_path / "run",
        "zoo": tmp_path / "zoo",
        "selfplay.total_interactions": 200,
        "selfplay.phase_interactions": 200,
        "selfplay.snapshot_every": 100,
        "selfplay.num_games": 2,
        "game.num_distractors": "[0, 1]",
        "wandb": "disabled",
    }
    for role in ("tracker", "target", "distractor"):
        overrides.update({f"{role}.n_steps": 16, f"{role}.batch_size": 32, f"{role}.n_epochs": 1})
    args = [*_sets(**overrides), "--no-progress"]
    original = AlternatingSelfPlay._on_interactions

    def interrupted(self, n: int) -> None:
        original(self, n)
        if self.state["interactions"] >= 130:
            raise KeyboardInterrupt  # Ctrl-C between two snapshots

    monkeypatch.setattr(AlternatingSelfPlay, "_on_interactions", interrupted)
    command = _interrupted(capsys, main, args)
    state = json.loads((tmp_path / "run" / "state.json").read_text())
    assert state["interactions"] >= 130  # not the 100 of the last snapshot
    assert command.startswith("python -m sb3_avt.train_meta ") and command.endswith(" --resume")
    monkeypatch.setattr(AlternatingSelfPlay, "_on_interactions", original)
    final = main([*args, "--resume"])
    assert final["interactions"] >= 200


def test_ctrl_c_in_distillation_and_a_baseline_checkpoints(tmp_path, tiny_pool, monkeypatch, capsys):
    from sb3_avt.baselines.visual_rl import VisualRLTrainer
    from sb3_avt.distill.__main__ import main as distill
    from sb3_avt.distill.trainer import DaggerTrainer
    from sb3_avt.train_baseline import main as train_baseline

    def run(self):
        self.state[counter] = 7  # as if seven steps had been collected since the last checkpoint
        raise KeyboardInterrupt

    monkeypatch.setattr(DaggerTrainer, "run", run)
    monkeypatch.setattr(VisualRLTrainer, "run", run)
    distill_args = _sets(
        zoo=tiny_pool.root,
        run_dir=tmp_path / "distill",
        wandb="disabled",
        eval_every=0,
        **{"game.max_steps": 12, "game.renderer": "tiny", "sampler.num_samplers": 0},
        **{"student.attention": "false", "learner.device": "cpu"},
    )
    counter = "steps"
    command = _interrupted(capsys, distill, [*distill_args, "--no-progress"])
    assert command.startswith("python -m sb3_avt.distill ") and command.endswith(" --resume")
    assert json.loads((tmp_path / "distill" / "state.json").read_text())["steps"] == 7

    baseline_args = _sets(
        method="sarl",
        num_games=1,
        image_size=115,
        max_steps=10,
        renderer="tiny",
        device="cpu",
        wandb="disabled",
        runs_root=tmp_path / "runs",
        pools_root=tmp_path / "zoo",
    )
    counter = "interactions"
    command = _interrupted(capsys, train_baseline, [*baseline_args, "--no-progress"])
    assert command.startswith("python -m sb3_avt.train_baseline ") and command.endswith(" --resume")
    assert json.loads((tmp_path / "runs" / "sarl" / "state.json").read_text())["interactions"] == 7


@pytest.mark.parametrize(
    ("module", "example", "key"),
    [
        ("sb3_avt.train_meta", "selfplay.num_games=4", "num_games: 4"),
        ("sb3_avt.finetune_tracker", "finetune.interactions=96", "interactions: 96"),
        ("sb3_avt.distill.__main__", "learner.batch_size=16", "batch_size: 16"),
        ("sb3_avt.train_baseline", "interactions=20000", "interactions: 20000"),
        ("sb3_avt.adversarial_test", "interactions=20000", "interactions: 20000"),
    ],
)
def test_print_config_shows_the_resolved_config_and_the_help_example_is_valid(module, example, key, capsys):
    main = importlib.import_module(module).main
    with pytest.raises(SystemExit) as done:
        main(["--set", example, "--print-config"])
    out, err = capsys.readouterr()
    assert done.value.code == 0 and not err
    assert (
        key in out.splitlines()
        or f"  {key}" in out.splitlines()
        or any(line.strip() == key for line in out.splitlines())
    )
    with pytest.raises(SystemExit):
        main(["--help"])
    assert f"--set {example}" in " ".join(capsys.readouterr().out.split())
