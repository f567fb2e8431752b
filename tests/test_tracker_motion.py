"""Issue 14's motion readings: off by default, what they say (the tracker's smoothed velocity and
whether its last move was blocked), and the stages that give a tracker trained with them what it
reads (a tracker widened to read them acts as it did without: ``tests/test_range_readings.py``)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from sb3_avt.envs import EnvConfig
from sb3_avt.envs.observations import TrackerView, motion_of
from sb3_avt.envs.tracking_env import TrackingParallelEnv
from sb3_avt.policies.meta import meta_policy_kwargs
from sb3_avt.pool.zoo import Zoo


def test_off_by_default_and_only_the_trackers_state_holds_them():
    env = TrackingParallelEnv(EnvConfig())
    obs, _ = env.reset(seed=0)
    assert "motion" not in obs["tracker"] and not motion_of(env.observation_space("tracker"))
    assert "use_motion" not in meta_policy_kwargs("tracker")["features_extractor_kwargs"]
    assert "tracker_motion" not in TrackerView().env_kwargs()  # files and env kwargs as before
    env.close()
    env = TrackingParallelEnv(EnvConfig(tracker_motion=True, num_distractors=1))
    obs, _ = env.reset(seed=0)
    assert obs["tracker"]["motion"].shape == (3,) and "motion" not in obs["target"]
    np.testing.assert_array_equal(obs["tracker"]["motion"], 0.0)  # at rest, not blocked
    assert "motion" not in env.observation_space("target").spaces
    assert TrackerView.of(env.observation_space("tracker")).env_kwargs()["tracker_motion"] is True
    env.close()


@pytest.mark.parametrize("bad", [1, "yes", None])
def test_bad_values_are_refused(bad):
    with pytest.raises(ValueError, match=r"tracker_motion=.* invalid; valid: True or False"):
        EnvConfig(tracker_motion=bad)


def test_they_need_the_grounded_state_and_only_the_tracker_reads_them():
    with pytest.raises(ValueError, match="tracker_motion=True needs the grounded state"):
        EnvConfig(tracker_motion=True, observation="image")
    with pytest.raises(ValueError, match="motion=True given for role 'distractor'; only the tracker"):
        meta_policy_kwargs("distractor", 0, True)


def test_pettingzoo_api_with_motion_on():
    env = TrackingParallelEnv(EnvConfig(tracker_motion=True, range_readings=4, num_distractors=2))
    parallel_api_test(env, num_cycles=40)
    env.close()


def test_they_read_the_smoothed_velocity_and_the_blocked_flag():
    env = TrackingParallelEnv(EnvConfig(tracker_motion=True, num_distractors=0))
    env.reset(seed=3)
    obs, *_ = env.step({a: 0 for a in env.agents})  # forward: 2 m/s through the 0.6 filter
    v, w, blocked = obs["tracker"]["motion"]
    assert v == pytest.approx(env._velocity[0, 0] / 2.0, abs=1e-6) and v > 0.0
    assert w == pytest.approx(0.0, abs=1e-6) and blocked == 0.0
    obs, *_ = env.step({a: 4 for a in env.agents})  # turn left: 45 deg/s through the filter
    assert obs["tracker"]["motion"][1] == pytest.approx(env._velocity[0, 1] / math.radians(45.0), abs=1e-6)
    # Drive the tracker and the target into each other: the moves are blocked.
    half = env.scene.half_x
    env.poses = np.array([[half - 3.0, 0.0, 0.0], [half - 2.4, 0.0, math.pi]])  # facing each other
    env.world.place(env.poses, 2)
    for _ in range(3):
        obs, *_ = env.step({a: 0 for a in env.agents})
    assert obs["tracker"]["motion"][2] == 1.0 and env._collided[0]
    env.close()


def test_finetuning_with_motion_widens_the_tracker_and_evaluates(tmp_path, tiny_finetune):
    from sb3_avt.evaluate_meta import main as evaluate_meta

    entry = tiny_finetune(tmp_path, "finetune.interactions=32", "game.tracker_motion=true")
    zoo = Zoo.open(tmp_path / "zoo")
    assert motion_of(zoo.load_policy(entry).observation_space)
    assert not motion_of(zoo.load_policy(zoo.get("tracker", 200)).observation_space)
    out = tmp_path / "results"
    common = ["--zoo", str(tmp_path / "zoo"), "--episodes", "1", "--max-steps", "5", "--no-progress"]
    evaluate_meta([*common, "--out", str(out), "--parts", "table"])
    assert json.loads((out / "meta_tracker.json").read_text())["tracker_motion"] is True


def test_finetune_tracker_motion_gives_it_in_the_finetuning_only(tmp_path, tiny_finetune):
    from sb3_avt.selfplay.config import MetaConfig

    config = MetaConfig.from_preset("quick", ["finetune.tracker_motion=true"])
    assert not config.game.env_config().tracker_motion  # self-play: the game's
    assert config.finetune_env_config().tracker_motion
    assert (
        MetaConfig.from_preset("quick").finetune_env_config()
        == MetaConfig.from_preset("quick").game.env_config()
    )
    with pytest.raises(ValueError, match="finetune.tracker_motion: 'maybe' fits none of bool"):
        MetaConfig.from_preset("quick", ["finetune.tracker_motion=maybe"])
    entry = tiny_finetune(tmp_path, "finetune.interactions=32", "finetune.tracker_motion=true")
    zoo = Zoo.open(tmp_path / "zoo")
    assert motion_of(zoo.load_policy(entry).observation_space)
    assert not motion_of(zoo.load_policy(zoo.get("tracker", 200)).observation_space)


def test_a_tracker_with_motion_refuses_to_lose_it(tmp_path, tiny_finetune):
    from sb3_avt.selfplay.config import MetaConfig
    from sb3_avt.selfplay.trainer import TrackerFinetuner

    entry = tiny_finetune(tmp_path, "finetune.interactions=32", "game.tracker_motion=true")
    config = MetaConfig.from_preset(
        "quick",
        [
            f"zoo={tmp_path / 'zoo'}",
            f"run_dir={tmp_path / 'again'}",
            "wandb=disabled",
            f"finetune.start_step={entry.step}",
        ],
    )
    with pytest.raises(ValueError, match="reads 0 range readings and motion=True; valid: the tracker's own"):
        TrackerFinetuner(config, progress=False)


def test_a_teacher_that_reads_its_motion_gets_it_in_the_students_games(tmp_path, meta_model):
    from sb3_avt.distill.config import DistillConfig
    from sb3_avt.distill.models import make_student_policy, teacher_entry
    from sb3_avt.distill.sampler import make_sampler

    zoo = Zoo.create(tmp_path / "pool")
    zoo.add("target", meta_model("target", 0), 0, optimizer=False)
    zoo.add("distractor", meta_model("distractor", 1), 0, optimizer=False)
    zoo.add("tracker", meta_model("tracker", 2, 0, True), 10, metrics={"meta_tracker": True}, optimizer=False)
    config = DistillConfig.from_preset(
        "quick", ["game.max_steps=8", "game.renderer=tiny", "student.attention=false"]
    )
    sampler = make_sampler(config, zoo, teacher_entry(zoo), make_student_policy(config), seed=1)
    try:
        episode = sampler.collect(min_episodes=1)[0]
        assert all(g.config.tracker_motion for g in sampler.env.games)
        assert episode.length >= 1 and np.isfinite(episode.teacher_probs).all()
    finally:
        sampler.close()


def test_evaluate_gives_a_tracker_its_motion(tmp_path, meta_model):
    from sb3_avt.evaluate import main as evaluate

    zoo = Zoo.create(tmp_path / "pool")
    zoo.add("tracker", meta_model("tracker", 2, 0, True), 10, metrics={"meta_tracker": True}, optimizer=False)
    out = tmp_path / "nav.json"
    evaluate(
        ["--zoo", str(zoo.root), "--settings", "nav-1", "--episodes", "1", "--max-steps", "5"]
        + ["--no-progress", "--out", str(out)]
    )
    assert json.loads(out.read_text())["metadata"]["env_kwargs"]["tracker_motion"] is True


def test_each_tracker_of_a_curriculum_reads_what_it_was_trained_with():
    """The shipped teacher reads its motion, the follower the plain state (issue 42's KeyError)."""
    from sb3_avt.baselines.follower import PrivilegedFollower
    from sb3_avt.evaluation.meta import meta_tracker_entry, sb3_tracker, view_of
    from sb3_avt.pool import open_pool

    zoo = open_pool("zoo/meta")
    assert view_of(sb3_tracker(zoo, meta_tracker_entry(zoo))).motion
    assert view_of(PrivilegedFollower()) == TrackerView()
