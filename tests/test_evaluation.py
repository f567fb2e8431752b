"""Evaluation core: metrics on synthetic episodes, the runner's settings and errors, results files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sb3_avt.baselines.follower import PrivilegedFollower
from sb3_avt.common.actors import RandomActor
from sb3_avt.envs.constants import NUM_ACTIONS
from sb3_avt.evaluate import main
from sb3_avt.measure.metrics import EpisodeAccumulator, EpisodeRecord, record_episode, summarise
from sb3_avt.measure.results import load_results, save_results
from sb3_avt.measure.runner import Setting, as_actor, evaluate, evaluate_settings
from sb3_avt.reporting.tables import format_table, print_table

MAX = 500


def info(visible: bool = True, mislead: bool = False, in_view: int = 0, collision: bool = False) -> dict:
    return {
        "target_visible": visible,
        "mislead": mislead,
        "distractors_in_view": in_view,
        "collision": collision,
        "num_distractors": 2,
    }


def episode(length: int, tail: list[dict] | None = None, reward: float = 0.5) -> EpisodeRecord:
    """An episode of ``length`` steps with the target seen, whose last steps are ``tail``."""
    tail = tail or []
    infos = [info() for _ in range(length - len(tail))] + tail
    return record_episode([reward] * length, infos, max_steps=MAX, seed=3)


# -- metrics -------------------------------------------------------------------------------------
def test_full_episode_is_a_success():
    r = episode(MAX)
    assert (r.success, r.failure, r.length, r.seed) == (True, None, MAX, 3)
    assert r.episode_return == pytest.approx(0.5 * MAX)


@pytest.mark.parametrize(("seen", "success"), [(3, True), (2, False), (10, True), (0, False)])
def test_success_needs_three_of_the_last_ten_steps(seen, success):
    tail = [info(visible=k < seen) for k in range(10)]
    r = episode(MAX, tail)
    assert r.success is success
    assert r.failure == (None if success else "lost")


def test_max_length_with_target_unseen_at_the_end_is_a_failure():
    r = episode(MAX, [info(visible=False) for _ in range(10)])
    assert (r.success, r.failure, r.length) == (False, "lost", MAX)


def test_early_end_is_never_a_success():
    assert episode(120).failure == "lost"


@pytest.mark.parametrize(("misled", "kind"), [(26, "mislead"), (25, "lost"), (50, "mislead"), (0, "lost")])
def test_failure_is_mislead_when_more_than_half_of_the_last_50_steps(misled, kind):
    # Mislead early in the episode does not count: only the last 50 steps do.
    tail = [info(visible=False, mislead=k < misled) for k in range(50)]
    r = episode(200, [info(mislead=True) for _ in range(40)] + tail)
    assert r.failure == kind


def test_accumulator_counts_collisions_and_distractors_in_view():
    acc = EpisodeAccumulator(max_steps=4)
    for k in range(4):
        acc.add(1.0, info(in_view=k, collision=k % 2 == 0))
    r = acc.record()
    assert (r.collisions, r.distractors_in_view, r.num_distractors, r.success) == (2, 1.5, 2, True)


def test_summary_arithmetic():
    records = [
        EpisodeRecord(1.0, 10, False, "lost", 1.0, 0, 1),
        EpisodeRecord(2.0, 20, False, "mislead", 0.0, 2, 1),
        EpisodeRecord(3.0, 30, True, None, 0.5, 4, 1),
    ]
    s = summarise(records)
    assert s["episodes"] == 3
    assert (s["AR"], s["EL"]) == pytest.approx((2.0, 20.0))
    assert s["AR_se"] == pytest.approx(1.0 / math.sqrt(3))
    assert s["EL_se"] == pytest.approx(10.0 / math.sqrt(3))
    assert (s["SR"], s["mislead"], s["lost"]) == pytest.approx((1 / 3, 1 / 3, 1 / 3))
    assert s["Freq"] == pytest.approx((10 * 1.0 + 0 + 30 * 0.5) / 60)  # pooled over steps
    assert s["collisions"] == pytest.approx(2.0)
    single = summarise(records[:1])
    assert single["AR_se"] is None and single["AR"] == 1.0


def test_metric_errors():
    with pytest.raises(ValueError, match="at least one"):
        summarise([])
    with pytest.raises(ValueError, match="failure"):
        EpisodeRecord(0.0, 1, True, "lost", 0.0, 0, 0)
    with pytest.raises(ValueError, match="unknown failure"):
        EpisodeRecord(0.0, 1, False, "bored", 0.0, 0, 0)
    with pytest.raises(ValueError, match="length"):
        record_episode([0.0], [])
    with pytest.raises(ValueError, match="no step"):
        EpisodeAccumulator().record()


# -- settings and runner -------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "kind", "n"),
    [("nav-0", "nav", 0), ("Nav-4", "nav", 4), ("meta_2", "meta", 2), (" META-1 ", "meta", 1)],
)
def test_setting_parse(text, kind, n):
    s = Setting.parse(text)
    assert (s.kind, s.num_distractors, s.name) == (kind, n, f"{kind}-{n}")
    assert Setting.parse(s) is s


@pytest.mark.parametrize("bad", ["nav-5", "nav", "foo-1", "", 3, "nav--1"])
def test_unknown_setting_is_a_value_error(bad):
    with pytest.raises(ValueError, match="valid: 'nav-x' or 'meta-x'"):
        Setting.parse(bad)
    with pytest.raises(ValueError, match="unknown setting"):
        evaluate(PrivilegedFollower(), bad, n_episodes=1)


def test_runner_argument_errors():
    follower = PrivilegedFollower()
    with pytest.raises(ValueError, match="needs opponents for roles \\['target', 'distractor'\\]"):
        evaluate(follower, "meta-2", n_episodes=1)
    with pytest.raises(ValueError, match="needs opponents for roles \\['distractor'\\]"):
        evaluate(
            follower,
            "meta-1",
            n_episodes=1,
            opponents={"target": RandomActor(np.random.default_rng(0), NUM_ACTIONS)},
        )
    with pytest.raises(ValueError, match="scripted navigator"):
        evaluate(
            follower,
            "nav-1",
            n_episodes=1,
            opponents={"target": RandomActor(np.random.default_rng(0), NUM_ACTIONS)},
        )
    with pytest.raises(ValueError, match="opponent roles \\['tracker'\\]"):
        evaluate(follower, "meta-0", n_episodes=1, opponents={"tracker": follower})
    with pytest.raises(ValueError, match="not allowed"):
        evaluate(follower, "nav-1", n_episodes=1, env_kwargs={"num_distractors": 3})
    with pytest.raises(ValueError, match="n_episodes"):
        evaluate(follower, "nav-1", n_episodes=0)
    with pytest.raises(TypeError, match="cannot drive"):
        as_actor(42)
    with pytest.raises(ValueError, match="empty"):
        evaluate_settings(follower, [])


def test_same_seed_same_result_and_seeds_per_episode():
    kwargs = {"n_episodes": 3, "seed": 7, "env_kwargs": {"max_steps": 80}, "progress": False}
    a = evaluate(PrivilegedFollower(), "nav-2", **kwargs)
    b = evaluate(PrivilegedFollower(), "nav-2", **kwargs)
    assert a.summary == b.summary and a.records == b.records
    assert [r.seed for r in a.records] == [7, 8, 9]
    assert all(r.num_distractors == 2 for r in a.records)
    c = evaluate(PrivilegedFollower(), "nav-2", **{**kwargs, "seed": 8})
    assert c.records[0] == a.records[1]  # episode i only depends on seed + i


class Recorder:
    """An actor that counts resets and remembers what it saw."""

    def __init__(self, action: int = 6) -> None:
        self.action, self.resets, self.seen = action, [], []

    def reset(self, agents):
        self.resets.append(list(agents))

    def act(self, observations):
        self.seen.append(dict(observations))
        return {a: self.action for a in observations}


def test_meta_setting_drives_opponents_and_shows_them_the_tracker_action():
    tracker, target, distractors = Recorder(action=4), Recorder(), Recorder(action=2)
    result = evaluate(
        tracker,
        "meta-2",
        n_episodes=2,
        opponents={"target": target, "distractor": distractors},
        env_kwargs={"max_steps": 20},
        progress=False,
    )
    assert [r.length for r in result.records] == [20, 20]
    assert tracker.resets == [["tracker"], ["tracker"]]
    assert target.resets == [["target"], ["target"]]
    assert distractors.resets == [["distractor_0", "distractor_1"]] * 2
    assert len(target.seen) == 40 and set(distractors.seen[0]) == {"distractor_0", "distractor_1"}
    for obs in [*target.seen, *distractors.seen]:
        for o in obs.values():
            assert np.argmax(o["tracker_action"]) == 4 and o["tracker_action"].sum() == 1


def test_plain_callable_tracker():
    result = evaluate(lambda obs: 6, "nav-0", n_episodes=1, env_kwargs={"max_steps": 30}, progress=False)
    assert result.records[0].length == 30


def test_sb3_model_tracker_is_sampled_reproducibly(tmp_path):
    torch = pytest.importorskip("torch")
    from stable_baselines3 import PPO

    from sb3_avt.envs import SingleAgentEnv, parallel_env

    torch.set_num_threads(1)
    env = SingleAgentEnv(parallel_env(num_distractors=1, scripted=("target", "distractor")))
    model = PPO("MultiInputPolicy", env, n_steps=32, batch_size=32, device="cpu", seed=0)
    env.close()
    kwargs = {"n_episodes": 2, "env_kwargs": {"max_steps": 40}, "progress": False}
    a, b = evaluate(model, "nav-1", **kwargs), evaluate(model, "nav-1", **kwargs)
    assert a.records == b.records
    path = tmp_path / "tracker.zip"
    model.save(path)
    out = tmp_path / "model.json"
    cli = [
        "--model",
        str(path),
        "--settings",
        "nav-1",
        "--episodes",
        "2",
        "--max-steps",
        "40",
        "--no-progress",
    ]
    results = main([*cli, "--out", str(out)])
    assert results["nav-1"].records == a.records  # loaded model, same seeds, same sampled episodes
    assert "PPO" in json.loads(out.read_text())["metadata"]["tracker"]


# -- results files, tables and the entry point ----------------------------------------------------
def test_results_json_round_trip_and_table(tmp_path, capsys):
    results = evaluate_settings(
        PrivilegedFollower(), ["nav-0", "nav-1"], n_episodes=2, env_kwargs={"max_steps": 30}, progress=False
    )
    assert list(results) == ["nav-0", "nav-1"]
    path = tmp_path / "sub" / "results.json"
    save_results(results, path, metadata={"seed": 0})
    assert [p.name for p in path.parent.iterdir()] == ["results.json"]  # no temporary file left
    loaded, metadata = load_results(path)
    assert metadata == {"seed": 0}
    assert {k: (r.summary, r.records) for k, r in loaded.items()} == {
        k: (r.summary, r.records) for k, r in results.items()
    }
    text = format_table(results, title="follower")
    for column in ("setting", "AR", "EL", "SR", "mislead", "lost", "Freq", "nav-0", "nav-1"):
        assert column in text
    print_table(results)
    assert "nav-1" in capsys.readouterr().out


def test_entry_point(tmp_path, capsys):
    out = tmp_path / "follower.json"
    results = main(
        ["--settings", "nav-0", "--episodes", "2", "--max-steps", "30", "--no-progress", "--out", str(out)]
    )
    data = json.loads(out.read_text())
    assert data["results"]["nav-0"]["summary"] == results["nav-0"].summary
    assert data["metadata"]["seed"] == 0 and "sb3_avt.evaluate" in data["metadata"]["command"]
    for bad in (["--settings", "meta-2"], ["--settings", "nav-9"], ["--episodes", "0"]):
        with pytest.raises(SystemExit) as e:
            main(bad)
        assert e.value.code == 2
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    assert "--settings" in capsys.readouterr().out


def test_random_tracker_entry_point():
    results = main(["--tracker", "random", "--settings", "nav-1", "--episodes", "1", "--no-progress"])
    assert 50 <= results["nav-1"].records[0].length <= 500  # a loss takes 50 unseen steps


def test_zoo_tracker_honours_deterministic(tiny_pool):
    from sb3_avt.stages.settings import build_tracker, make_parser

    for flag, expected in (([], False), (["--deterministic"], True)):
        tracker, actor = build_tracker(make_parser().parse_args(["--zoo", str(tiny_pool.root), *flag]))
        assert actor.deterministic is expected and tracker.view.observation == "state"
        assert "tracker-" in tracker.description and tracker.method == "teacher"


def test_entry_point_visibility_rule(tmp_path):
    out = tmp_path / "pixels.json"
    args = ["--settings", "nav-1", "--episodes", "1", "--max-steps", "20", "--renderer", "tiny"]
    main([*args, "--visibility", "pixels", "--out", str(out), "--no-progress"])
    assert json.loads(out.read_text())["metadata"]["env_kwargs"]["visibility"] == "pixels"
    with pytest.raises(SystemExit):
        main([*args, "--visibility", "eyes"])
