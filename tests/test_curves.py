"""Training curves drawn from a run folder's tensorboard events."""

from __future__ import annotations

import numpy as np
import pytest
from torch.utils.tensorboard import SummaryWriter

from sb3_avt.reporting.curves import main, moving_average, read_scalars, read_series, series_name

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _run(tmp_path, name="tb"):
    for part in ("first", "resumed"):  # a resumed run writes a second event file
        writer = SummaryWriter(str(tmp_path / name))
        steps = range(0, 50) if part == "first" else range(50, 80)
        for s in steps:
            writer.add_scalar("train/kl", 2.0 - s / 100, s)
            writer.add_scalar("episode/success", float(s % 2), s)
        writer.close()
    return tmp_path


def test_scalars_of_every_event_file_in_step_order(tmp_path):
    scalars = read_scalars(_run(tmp_path), ["train/kl", "episode/success"])
    steps, kl = scalars["train/kl"]
    np.testing.assert_array_equal(steps, np.arange(80))
    np.testing.assert_allclose(kl, 2.0 - np.arange(80) / 100, rtol=1e-6)
    with pytest.raises(ValueError, match=r"tags \['eval/SR'\] were not logged.*train/kl"):
        read_scalars(tmp_path, ["eval/SR"])
    with pytest.raises(ValueError, match="no tensorboard events"):
        read_scalars(tmp_path / "nothing", ["train/kl"])


def test_points_at_one_step_are_kept_and_can_be_drawn_against_another_tag(tmp_path, capsys):
    writer = SummaryWriter(str(tmp_path / "tb"))
    for k in range(6):  # training after collection: six updates logged at the last collected step
        writer.add_scalar("train/kl", 1.0 - k / 10, 500)
        writer.add_scalar("train/updates", float(5 * (k + 1)), 500)
    writer.add_scalar("episode/success", 1.0, 500)
    writer.close()
    steps, kl = read_scalars(tmp_path, ["train/kl"])["train/kl"]
    assert steps.tolist() == [500] * 6 and np.allclose(kl, 1.0 - np.arange(6) / 10)
    out = main(
        [str(tmp_path), "--tags", "train/kl", "--x", "train/updates", "--out", str(tmp_path / "u.png")]
    )
    assert out.read_bytes()[:8] == PNG_MAGIC
    with pytest.raises(SystemExit):  # logged once, not once per update
        main([str(tmp_path), "--tags", "episode/success", "--x", "train/updates"])
    assert "once per point" in capsys.readouterr().err


def test_moving_average():
    np.testing.assert_allclose(moving_average(np.array([1.0, 3.0, 5.0, 7.0]), 2), [1.0, 2.0, 4.0, 6.0])
    with pytest.raises(ValueError, match="window=0"):
        moving_average(np.ones(3), 0)


def test_cli_writes_the_picture(tmp_path, capsys):
    out = main(
        [str(_run(tmp_path)), "--tags", "train/kl", "episode/success", "--out", str(tmp_path / "c.png")]
    )
    assert out.read_bytes()[:8] == PNG_MAGIC and not list(tmp_path.glob(".*.tmp.png"))
    with pytest.raises(SystemExit):
        main([str(tmp_path), "--tags", "eval/SR"])
    assert "were not logged" in capsys.readouterr().err


def test_each_role_folder_is_its_own_series_never_merged(tmp_path, capsys):
    """Self-play: SB3 logs each role to ``tb/<role>_1``; one line per role, not a zig-zag of both."""
    for role, sign in (("tracker", 1.0), ("target", -1.0)):
        writer = SummaryWriter(str(tmp_path / "tb" / f"{role}_1"))
        for s in range(0, 40, 2):
            writer.add_scalar("rollout/ep_rew_mean", sign * s, s + (role == "target"))
        writer.close()
    series = read_series(tmp_path, ["rollout/ep_rew_mean"])["rollout/ep_rew_mean"]
    assert sorted(series) == ["target", "tracker"]
    assert np.all(series["tracker"][1] >= 0) and np.all(series["target"][1] <= 0)
    assert series["tracker"][0].tolist() == list(range(0, 40, 2))
    assert series_name(tmp_path, tmp_path / "tb" / "tracker_12" / "events") == "tracker"
    with pytest.raises(ValueError, match="logged by several series"):
        read_scalars(tmp_path, ["rollout/ep_rew_mean"])
    out = main([str(tmp_path), "--tags", "rollout/ep_rew_mean", "--out", str(tmp_path / "roles.png")])
    assert out.read_bytes()[:8] == PNG_MAGIC


def test_several_runs_are_one_line_each(tmp_path, capsys):
    for name, offset in (("a", 0.0), ("b", 1.0)):
        writer = SummaryWriter(str(tmp_path / name / "tb"))
        for k in range(5):
            writer.add_scalar("train/kl", offset + k, 10 * k)
            writer.add_scalar("train/updates", float(k + 1), 10 * k)
        writer.close()
    runs = [str(tmp_path / "a"), str(tmp_path / "b")]
    out = main(
        [
            *runs,
            "--labels",
            "first",
            "second",
            "--tags",
            "train/kl",
            "--x",
            "train/updates",
            "--out",
            str(tmp_path / "ab.png"),
        ]
    )
    assert out.read_bytes()[:8] == PNG_MAGIC
    with pytest.raises(SystemExit):
        main([*runs, "--labels", "only-one", "--tags", "train/kl"])
    assert "--labels gives 1 names for 2 run folders" in capsys.readouterr().err


def test_runs_of_two_stages_compared_on_wall_clock_through_tag_alternatives(tmp_path):
    """A distillation logs ``episode_pool/success``, an RL baseline ``selfplay/success``: ``a|b``
    puts both in one panel; ``wall`` measures minutes from each run's first event."""
    student, baseline = tmp_path / "student", tmp_path / "baseline"
    for run, tag in ((student, "episode_pool/success"), (baseline, "selfplay/success")):
        writer = SummaryWriter(str(run / "tb"))
        for s in range(5):
            writer.add_scalar(tag, s / 4, s * 100, walltime=1000.0 + 60.0 * s)
        writer.close()
    wanted = "episode_pool/success|selfplay/success"
    for run in (student, baseline):
        xs, values = read_series(run, [wanted], x="wall")[wanted][""]
        assert np.allclose(values, np.arange(5) / 4)
        assert np.all(np.diff(xs) > 0.99) and 0 <= xs[0] < 1  # a minute apart, from the first event
        steps, _ = read_series(run, [wanted])[wanted][""]
        assert steps.tolist() == [0, 100, 200, 300, 400]
    with pytest.raises(ValueError, match="x='hours'"):
        read_series(student, [wanted], x="hours")
    with pytest.raises(ValueError, match=r"tags \['a\|b'\] were not logged"):
        read_series(student, ["a|b"])
    out = main(
        [str(student), str(baseline), "--tags", wanted, "--x", "wall", "--out", str(tmp_path / "w.png")]
    )
    assert out.read_bytes()[:8] == PNG_MAGIC
