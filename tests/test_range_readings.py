"""Issue 14's range readings: off by default, what they measure, and a tracker widened to read them
that acts exactly as it did without them."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch as th
from pettingzoo.test import parallel_api_test

from sb3_avt.envs import EnvConfig
from sb3_avt.envs.constants import RANGE_MAX
from sb3_avt.envs.observations import range_readings_of
from sb3_avt.envs.tracking_env import TrackingParallelEnv
from sb3_avt.policies.meta import meta_policy_kwargs, widen_inputs
from sb3_avt.pool.zoo import Zoo


def test_off_by_default_the_grounded_state_is_as_every_pool_was_trained_with():
    env = TrackingParallelEnv(EnvConfig())
    obs, _ = env.reset(seed=0)
    assert set(env.observation_space("tracker").spaces) == {"mask", "poses", "tracker_action"}
    assert set(obs["tracker"]) == {"mask", "poses", "tracker_action"}
    assert range_readings_of(env.observation_space("tracker")) == 0
    assert meta_policy_kwargs("tracker") == meta_policy_kwargs("tracker", 0)
    assert "use_ranges" not in meta_policy_kwargs("tracker")["features_extractor_kwargs"]
    env.close()


@pytest.mark.parametrize("bad", [-1, 33, True, 1.5, "8"])
def test_bad_counts_are_refused_with_the_valid_range(bad):
    with pytest.raises(ValueError, match=r"range_readings=.* invalid; valid: an int in 0..32"):
        EnvConfig(range_readings=bad)


def test_readings_need_the_grounded_state_and_only_the_tracker_reads_them():
    with pytest.raises(ValueError, match="range_readings=4 needs the grounded state"):
        EnvConfig(range_readings=4, observation="image")
    with pytest.raises(ValueError, match="only the tracker reads them"):
        meta_policy_kwargs("target", 4)
    env = TrackingParallelEnv(EnvConfig(range_readings=4, observation="both", image_size=64))
    obs, _ = env.reset(seed=1)
    assert obs["tracker"]["ranges"].shape == (4,) and "image" in obs["tracker"]
    assert "ranges" not in obs["target"] and "ranges" not in env.observation_space("target").spaces
    env.close()


def test_pettingzoo_api_with_readings_on():
    env = TrackingParallelEnv(EnvConfig(range_readings=8, num_distractors=2))
    parallel_api_test(env, num_cycles=40)
    env.close()


def test_readings_measure_walls_and_obstacles_not_players():
    env = TrackingParallelEnv(EnvConfig(range_readings=4, num_distractors=0))
    env.reset(seed=2)
    world = env.world
    half = env.scene.half_x  # the room's walls stand at x = +-half, y = +-half
    tracker = np.array([half - 1.0, 0.0, 0.0])  # 1 m from the +x wall, facing it
    world.place(np.array([tracker, [half - 0.5, 0.0, 0.0]]), 2)  # the target right in between
    near, left, back, right = world.ranges(tracker, 4)
    assert near == pytest.approx(1.0 - 1.0 / RANGE_MAX, abs=1e-3)  # the wall, through the target
    assert back == 0.0  # the far wall is beyond RANGE_MAX
    assert left == pytest.approx(right, abs=1e-3)  # the room is symmetric about y = 0
    turned = world.ranges(np.array([half - 1.0, 0.0, np.pi / 2]), 4)
    assert turned[3] == pytest.approx(near, abs=1e-3)  # the wall is now on the right
    obs, *_ = env.step({a: 6 for a in env.agents})
    np.testing.assert_allclose(obs["tracker"]["ranges"], world.ranges(env.poses[0], 4), atol=1e-6)
    env.close()


@pytest.mark.parametrize(
    ("source_inputs", "target_inputs", "new"),
    [((0, False), (6, False), 6), ((4, False), (4, True), 3), ((0, False), (4, True), 7)],
    ids=["ranges", "motion", "both"],
)
def test_a_widened_tracker_acts_and_values_as_the_one_it_came_from(
    meta_model, source_inputs, target_inputs, new
):
    """Range readings, the tracker's motion (``tests/test_tracker_motion.py``) or both, added by
    :func:`widen_inputs`: the new inputs' LSTM columns start at zero, so nothing changes."""
    source, target = meta_model("tracker", 3, *source_inputs), meta_model("tracker", 4, *target_inputs)
    widen_inputs(source.policy, target.policy)
    rng = np.random.default_rng(5)
    space = target.observation_space
    obs = {k: rng.uniform(0, 1, (5, *s.shape)).astype(np.float32) for k, s in space.spaces.items()}
    obs["mask"][:] = 0.0
    obs["mask"][:, :3] = 1.0
    with th.no_grad():
        wide, _ = target.policy.obs_to_tensor(obs)
        narrow, _ = source.policy.obs_to_tensor({k: obs[k] for k in source.observation_space.spaces})
        state = (th.zeros(1, 5, 128), th.zeros(1, 5, 128))
        starts = th.ones(5)
        p_wide = target.policy.get_distribution(wide, state, starts)[0].distribution.probs
        p_narrow = source.policy.get_distribution(narrow, state, starts)[0].distribution.probs
        v_wide = target.policy.predict_values(wide, state, starts)
        v_narrow = source.policy.predict_values(narrow, state, starts)
    np.testing.assert_allclose(p_wide.numpy(), p_narrow.numpy(), atol=1e-6)
    np.testing.assert_allclose(v_wide.numpy(), v_narrow.numpy(), atol=1e-6)
    for lstm in (target.policy.lstm_actor, target.policy.lstm_critic):
        assert th.count_nonzero(lstm.weight_ih_l0[:, -new:]) == 0  # zeros, not junk
        assert th.count_nonzero(lstm.weight_ih_l0[:, :-new]) > 0
    with pytest.raises(ValueError, match="needs a target whose inputs extend the source's"):
        widen_inputs(target.policy, source.policy)
    # the new inputs come last: a source with its motion cannot be widened to add range readings
    if target_inputs[1]:
        with pytest.raises(ValueError, match="inputs extend the source's"):
            widen_inputs(meta_model("tracker", 6, 0, True).policy, target.policy)


def test_finetuning_with_readings_widens_the_self_play_tracker_and_evaluates(tmp_path, tiny_finetune):
    from sb3_avt.evaluate_meta import main as evaluate_meta

    entry = tiny_finetune(tmp_path, "finetune.interactions=32", "game.range_readings=4")
    zoo = Zoo.open(tmp_path / "zoo")
    assert range_readings_of(zoo.load_policy(entry).observation_space) == 4
    assert range_readings_of(zoo.load_policy(zoo.get("tracker", 200)).observation_space) == 0
    out = tmp_path / "results"
    common = ["--zoo", str(tmp_path / "zoo"), "--episodes", "1", "--max-steps", "5", "--no-progress"]
    evaluate_meta([*common, "--out", str(out), "--parts", "table"])
    assert json.loads((out / "meta_tracker.json").read_text())["range_readings"] == 4


def test_a_teacher_that_reads_ranges_gets_them_in_the_students_games(tmp_path, meta_model):
    from sb3_avt.distill.config import DistillConfig
    from sb3_avt.distill.models import make_student_policy, teacher_entry
    from sb3_avt.distill.sampler import make_sampler

    zoo = Zoo.create(tmp_path / "pool")
    zoo.add("target", meta_model("target", 0), 0, optimizer=False)
    zoo.add("distractor", meta_model("distractor", 1), 0, optimizer=False)
    zoo.add("tracker", meta_model("tracker", 2, 4), 10, metrics={"meta_tracker": True}, optimizer=False)
    config = DistillConfig.from_preset(
        "quick", ["game.max_steps=8", "game.renderer=tiny", "student.attention=false"]
    )
    sampler = make_sampler(config, zoo, teacher_entry(zoo), make_student_policy(config), seed=1)
    try:
        episode = sampler.collect(min_episodes=1)[0]
        assert all(g.config.range_readings == 4 for g in sampler.env.games)
        assert episode.length >= 1 and np.isfinite(episode.teacher_probs).all()
    finally:
        sampler.close()


def test_evaluate_tracker_and_the_adversarial_test_give_a_tracker_its_readings(tmp_path, meta_model):
    """A meta tracker that reads range readings plays every column of ``evaluate_tracker`` and every
    seed of ``adversarial_test`` with them (its observation space says how many)."""
    from sb3_avt.adversarial_test import main as adversarial
    from sb3_avt.evaluate_tracker import main as evaluate_tracker

    zoo = Zoo.create(tmp_path / "pool")
    zoo.add("target", meta_model("target", 0), 0, optimizer=False)
    zoo.add("distractor", meta_model("distractor", 1), 0, optimizer=False)
    zoo.add("tracker", meta_model("tracker", 2, 4), 10, metrics={"meta_tracker": True}, optimizer=False)
    out = tmp_path / "columns"
    rows = evaluate_tracker(
        [
            "--zoo",
            str(zoo.root),
            "--tracker",
            "meta",
            "--tables",
            "ablation",
            "--episodes",
            "1",
            "--max-steps",
            "5",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert set(rows["simple_room"]) == {"Nav-4", "Meta-2"}
    (written,) = out.glob("*_simple_room.json")
    assert json.loads(written.read_text())["range_readings"] == 4
    payload = adversarial(
        [
            "--zoo",
            str(zoo.root),
            "--tracker",
            "meta",
            "--preset",
            "quick",
            "--interactions",
            "40",
            "--seeds",
            "0",
            "--out",
            str(tmp_path / "adversarial"),
            "--no-progress",
            "--set",
            "phase_interactions=20",
            "--set",
            "eval_every=20",
            "--set",
            "eval_episodes=1",
            "--set",
            "max_steps=10",
            "--set",
            "target.n_steps=8",
            "--set",
            "target.batch_size=16",
            "--set",
            "distractor.n_steps=8",
            "--set",
            "distractor.batch_size=16",
        ]
    )
    (result,) = payload["trackers"].values()
    assert result["curves"] and result["curves"][0]["interactions"][-1] == 40
