"""Self-play: the single-learner VecEnv, dead-slot masking, the trainer's snapshots and resume."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch as th
from numerics import assert_close_by_norm  # tests/numerics.py

from sb3_avt.common.actors import CallableActor, RandomActor
from sb3_avt.envs import EnvConfig
from sb3_avt.envs.constants import NUM_ACTIONS
from sb3_avt.policies.meta import meta_policy_kwargs
from sb3_avt.pool.zoo import Zoo, ZooError
from sb3_avt.selfplay.algorithm import SelfPlayPPO
from sb3_avt.selfplay.config import MetaConfig
from sb3_avt.selfplay.opponents import PoolOpponents
from sb3_avt.selfplay.trainer import AlternatingSelfPlay
from sb3_avt.selfplay.vec_env import FixedOpponents, SelfPlayVecEnv


def _opponents(seed: int = 0) -> FixedOpponents:
    rng = np.random.default_rng(seed)

    def tracker(obs):  # a deterministic function of the observation, so its action can be checked
        return int(np.argmax(obs["poses"][1])) % 7

    return FixedOpponents(
        {
            "tracker": CallableActor(tracker),
            "target": RandomActor(rng, NUM_ACTIONS),
            "distractor": RandomActor(rng, NUM_ACTIONS),
        }
    )


def test_target_learner_sees_the_tracker_action_it_then_executes():
    env = SelfPlayVecEnv(EnvConfig(num_distractors=(0, 2)), "target", _opponents(), num_games=3, seed=1)
    obs = env.reset()
    for _ in range(40):
        shown = obs["tracker_action"].argmax(axis=1)
        alive = [g.agents != [] for g in env.games]
        obs, _, dones, _ = env.step(np.full(env.num_envs, 6))
        for k, game in enumerate(env.games):
            if alive[k] and not dones[k]:
                assert game._tracker_action == shown[k]
    env.close()


def test_distractor_slots_dead_or_alive():
    env = SelfPlayVecEnv(EnvConfig(num_distractors=(0, 3)), "distractor", _opponents(), num_games=4, seed=2)
    assert env.num_envs == 12
    obs = env.reset()
    for _ in range(30):
        counts = [g.num_distractors for g in env.games]
        valid = np.array([j < counts[g] for g in range(4) for j in range(3)])
        np.testing.assert_array_equal(obs["mask"].sum(axis=1) > 0, valid)
        assert np.all(obs["poses"][~valid] == 0)
        obs, rewards, dones, infos = env.step(np.random.default_rng(0).integers(7, size=12))
        assert np.all(rewards[~valid] == 0.0)
        for s in np.flatnonzero(~valid):
            assert "episode" not in infos[s]
    env.close()


def test_bad_learner_and_scripted_learner():
    with pytest.raises(ValueError, match="unknown learner role 'referee'"):
        SelfPlayVecEnv(EnvConfig(), "referee", _opponents())
    with pytest.raises(ValueError, match="is scripted"):
        SelfPlayVecEnv(EnvConfig(scripted=("target",)), "target", _opponents())
    with pytest.raises(ValueError, match="high end of at least 1"):
        SelfPlayVecEnv(EnvConfig(num_distractors=0), "distractor", _opponents())


def _trained_distractor(env_seed: int) -> tuple[SelfPlayVecEnv, SelfPlayPPO]:
    """A distractor learner after one rollout and update in 3 games of 0..2 distractors."""
    th.manual_seed(0)
    env = SelfPlayVecEnv(
        EnvConfig(num_distractors=(0, 2)), "distractor", _opponents(), num_games=3, seed=env_seed
    )
    model = SelfPlayPPO(
        "MultiInputLstmPolicy",
        env,
        n_steps=32,
        batch_size=64,
        policy_kwargs=meta_policy_kwargs("distractor"),
        seed=0,
    )
    model.learn(32 * env.num_envs)
    return env, model


def test_dead_slots_never_enter_the_loss():
    env, model = _trained_distractor(3)
    buffer = model.rollout_buffer
    seen_dead = seen_live = 0
    for batch in buffer.get(64):
        mask = batch.mask.numpy() > 0
        live_obs = batch.observations["mask"].numpy().sum(axis=1) > 0
        assert not np.any(mask & ~live_obs), "a dead or padding step is weighted in the loss"
        seen_dead += int(np.sum(~live_obs))
        seen_live += int(np.sum(mask))
    assert seen_dead > 0 and seen_live > 0
    env.close()


def test_dropping_dead_sequences_changes_no_loss_or_gradient():
    """The compacted minibatches give the stock batches' masked losses and gradients."""
    env, model = _trained_distractor(5)
    buffer, policy = model.rollout_buffer, model.policy

    def loss_and_grads(batch):
        policy.zero_grad()
        actions = batch.actions.long().flatten()
        values, log_prob, entropy = policy.evaluate_actions(
            batch.observations, actions, batch.lstm_states, batch.episode_starts
        )
        m = batch.mask > 1e-8
        loss = (
            -th.mean((batch.advantages * log_prob)[m])
            + th.mean(((batch.returns - values.flatten()) ** 2)[m])
            - th.mean(entropy[m])
        )
        loss.backward()
        return float(loss.detach()), [p.grad.clone() for p in policy.parameters() if p.grad is not None]

    results = {}
    for compact in (False, True):
        buffer.compact = compact
        np.random.seed(7)  # the buffer's split point
        results[compact] = [(b.lstm_states.pi[0].shape[1], *loss_and_grads(b)) for b in buffer.get(64)]
    assert len(results[False]) == len(results[True]) > 0
    fewer = 0
    for (n_full, loss_full, grads_full), (n_compact, loss_compact, grads_compact) in zip(
        results[False], results[True], strict=True
    ):
        fewer += n_compact < n_full
        assert loss_compact == pytest.approx(loss_full, rel=1e-5, abs=1e-6)
        for a, b in zip(grads_full, grads_compact, strict=True):
            assert_close_by_norm(b, a, rel=1e-4, msg="gradient")  # element-wise 1e-6 sits at float32 noise
    assert fewer > 0, "no minibatch had a dead sequence to drop"
    env.close()


def test_scripted_games_have_navigator_walkers_and_draw_no_team():
    drawn = []

    class Counting:
        def draw(self, roles, rng):
            drawn.append(tuple(roles))
            return _opponents().draw(roles, rng)

    env = SelfPlayVecEnv(
        EnvConfig(num_distractors=2), "tracker", Counting(), num_games=3, seed=0, scripted_games=1
    )
    env.reset()
    assert [sorted(g.agents) for g in env.games[:2]] == [
        ["distractor_0", "distractor_1", "target", "tracker"]
    ] * 2
    assert env.games[2].agents == ["tracker"]  # target and distractors walk on the navigator
    assert len(drawn) == 2
    for _ in range(5):
        env.step(np.zeros(3, dtype=int))
    poses = env.games[2].poses.copy()
    env.step(np.zeros(3, dtype=int))
    assert not np.allclose(poses[1:], env.games[2].poses[1:])  # the walkers move
    env.close()
    with pytest.raises(ValueError, match="scripted_games=4 invalid; valid: 0 to num_games=3"):
        SelfPlayVecEnv(EnvConfig(), "tracker", _opponents(), num_games=3, scripted_games=4)
    with pytest.raises(ValueError, match="needs the tracker learner"):
        SelfPlayVecEnv(EnvConfig(), "target", _opponents(), num_games=3, scripted_games=1)


def test_pool_opponents_team_and_errors(tmp_path):
    zoo = Zoo.create(tmp_path / "pool")
    source = PoolOpponents(zoo, "uniform")
    with pytest.raises(ZooError, match="target"):
        source.draw(["target", "distractor"], np.random.default_rng(0))
    env = SelfPlayVecEnv(EnvConfig(num_distractors=1), "target", _opponents(), num_games=1)
    target = SelfPlayPPO(
        "MultiInputLstmPolicy", env, n_steps=8, batch_size=8, policy_kwargs=meta_policy_kwargs("target")
    )
    for step in (0, 100):
        zoo.add("target", target, step, optimizer=False)
        zoo.add("distractor", target, step, optimizer=False)
    for s in range(10):
        source.draw(["target", "distractor"], np.random.default_rng(s))
    assert all(d["target"] == d["distractor"] for d in source.drawn)
    team = source.draw(["target", "distractor"], np.random.default_rng(0))
    # one bank for both roles (same network layout): a step's pooled opponents run in one pass
    assert team["target"].batch_group is team["distractor"].batch_group
    env.close()


def test_pool_of_another_observation_space_is_refused(tmp_path):
    import gymnasium as gym
    from sb3_contrib import RecurrentPPO

    zoo = Zoo.create(tmp_path / "pool")
    other = RecurrentPPO("MlpLstmPolicy", gym.make("CartPole-v1"), n_steps=8, batch_size=8)
    zoo.add("target", other, 0)
    with pytest.raises(ZooError, match="space"):
        PoolOpponents(zoo, "latest").draw(["target"], np.random.default_rng(0))


def _steps(zoo: Zoo, role: str) -> list[int]:
    return [e.step for e in zoo.entries(role)]


def test_trainer_snapshots_and_resumes_after_a_kill(tmp_path, tiny_meta):
    config = tiny_meta(tmp_path, total=800)
    trainer = AlternatingSelfPlay(config, progress=False)
    original = trainer._on_interactions

    def killed(n):
        original(n)
        if trainer.state["interactions"] >= 530:
            raise KeyboardInterrupt  # a kill in the middle of the third phase

    trainer._on_interactions = killed
    with pytest.raises(KeyboardInterrupt):
        trainer.run()
    trainer.close()
    before = {r: _steps(Zoo.open(config.zoo), r) for r in ("tracker", "target", "distractor")}
    assert before["target"] == [0, 100, 200, 300, 400, 500]
    state = json.loads((tmp_path / "run" / "state.json").read_text())
    assert state["interactions"] == 500 and state["phase"] == 2

    with pytest.raises(ValueError, match="--resume"):
        AlternatingSelfPlay(config, progress=False)
    resumed = AlternatingSelfPlay(config, resume=True, progress=False)
    final = resumed.run()
    resumed.close()
    assert final["interactions"] >= 800 and final["phase"] == 4
    zoo = Zoo.open(config.zoo)
    for role in ("tracker", "target", "distractor"):
        steps = _steps(zoo, role)
        assert steps == sorted(set(steps)), "duplicated pool entries"
        assert steps[: len(before[role])] == before[role], "a pool entry was lost"
        assert steps[-1] == 800
    zoo.verify()
    saved = (tmp_path / "run" / "config.yaml").read_text()
    assert "total_interactions: 800" in saved and (tmp_path / "run" / "run.json").exists()


def test_config_errors():
    with pytest.raises(ValueError, match="unknown preset 'huge'.*paper.*quick"):
        MetaConfig.from_preset("huge")
    with pytest.raises(ValueError, match=r"selfplay.order \['tracker', 'coach'\] invalid"):
        MetaConfig.from_preset("quick", ["selfplay.order=[tracker, coach]"])
    with pytest.raises(ValueError, match="selfplay.strategy='best' unknown"):
        MetaConfig.from_preset("quick", ["selfplay.strategy=best"])
    with pytest.raises(ValueError, match="unknown key 'gamma'"):
        MetaConfig.from_preset("quick", ["selfplay.gamma=0.9"])
    with pytest.raises(ValueError, match="num_distractors"):
        MetaConfig.from_preset("quick", ["game.num_distractors=[0, 7]"])
    assert MetaConfig.from_preset("paper").selfplay.total_interactions == 2_000_000
    # issue 14's teacher: 4M, 6 of 8 games on the walkers, 2-4 distractors, its motion read
    paper = MetaConfig.from_preset("paper")
    assert (paper.finetune.interactions, paper.finetune.navigator_games, paper.finetune.gamma) == (
        4_000_000,
        6,
        0.99,
    )
    assert paper.finetune_env_config().num_distractors == (2, 4) and paper.game.num_distractors == (0, 4)
    # the fine-tuning's world is the one the lever ran in (game.* overrides), self-play's is not
    lever = MetaConfig.from_preset("paper", ["game.tracker_motion=true", "finetune.tracker_motion=null"])
    assert paper.finetune_env_config() == lever.finetune_env_config()
    assert paper.game.env_config().tracker_motion is False
    with pytest.raises(ValueError, match="finetune.gamma=1.5 invalid"):
        MetaConfig.from_preset("quick", ["finetune.gamma=1.5"])
    with pytest.raises(
        ValueError, match="finetune.navigator_games=9 invalid; valid: 0 to finetune.num_games=8"
    ):
        MetaConfig.from_preset("quick", ["finetune.navigator_games=9"])


def test_finetune_replaces_the_games_distractors_and_contact_price_for_its_games_only(tmp_path, tiny_pool):
    """``finetune.num_distractors`` / ``finetune.player_contact_penalty`` give the fine-tuning games
    the world that ``game.*`` overrides gave them in issue 14's levers, while self-play keeps the
    game's; unset, the fine-tuning plays the game's world (the behaviour before the switch)."""
    from sb3_avt.selfplay.trainer import TrackerFinetuner

    stock = MetaConfig.from_preset("quick")
    assert stock.finetune_env_config() == stock.game.env_config()
    lever = MetaConfig.from_preset("quick", ["game.num_distractors=[2, 4]", "game.player_contact_penalty=-3"])
    over = ["finetune.num_distractors=[2, 4]", "finetune.player_contact_penalty=-3"]
    config = MetaConfig.from_preset(
        "quick", [*over, f"zoo={tiny_pool.root}", f"run_dir={tmp_path}", "wandb=disabled"]
    )
    assert config.finetune_env_config() == lever.game.env_config()
    assert config.game == stock.game  # self-play's world is unchanged
    finetuner = TrackerFinetuner(config, progress=False)
    try:
        assert finetuner.env.config == lever.game.env_config()
    finally:
        finetuner.close()
    with pytest.raises(ValueError, match=r"finetune: num_distractors=\(3, 9\) out of range"):
        MetaConfig.from_preset("quick", ["finetune.num_distractors=[3, 9]"])
    with pytest.raises(ValueError, match="finetune: player_contact_penalty=5.0 invalid"):
        MetaConfig.from_preset("quick", ["finetune.player_contact_penalty=5"])


def test_finetune_and_evaluate_meta_on_a_tiny_pool(tmp_path, tiny_finetune):
    from sb3_avt.evaluate_meta import main as evaluate_meta

    entry = tiny_finetune(
        tmp_path,
        "finetune.interactions=64",
        "finetune.navigator_games=1",
        "finetune.gamma=0.99",
        "finetune.ent_coef=0.002",
    )
    assert entry.metrics["meta_tracker"] and entry.step == 200 + entry.metrics["finetune_interactions"]
    assert entry.algorithm_kwargs["gamma"] == 0.99  # finetune.gamma replaced the tracker's discount
    assert entry.algorithm_kwargs["ent_coef"] == 0.002
    out = tmp_path / "results"
    result = evaluate_meta(
        [
            "--zoo",
            str(tmp_path / "zoo"),
            "--out",
            str(out),
            "--episodes",
            "2",
            "--curriculum-episodes",
            "2",
            "--curriculum-points",
            "2",
            "--no-progress",
        ]
    )
    assert set(result["table"]) == {"Nav-0", "Nav-1", "Nav-2", "Nav-3", "Nav-4", "Meta-2"}
    assert {r["step"] for r in result["curriculum"]} == {0, 200}
    for name in ("meta_tracker.json", "curriculum.json", "curriculum.png", "README.md"):
        assert (out / name).exists()
    assert json.loads((out / "meta_tracker.json").read_text())["collision"] == "contact"
    players = tmp_path / "players"
    common = ["--zoo", str(tmp_path / "zoo"), "--episodes", "1", "--max-steps", "5", "--no-progress"]
    evaluate_meta([*common, "--out", str(players), "--parts", "table", "--collision", "players"])
    table = json.loads((players / "meta_tracker.json").read_text())
    assert table["collision"] == "players" and table["max_steps"] == 5
    assert max(r["EL"] for r in table["rows"].values()) <= 5


def test_the_teachers_levers_are_config_switches_with_todays_defaults():
    """Issue 14: the collision rule and the fine-tuning's GAE lambda; the defaults are the rules
    and settings the shipped pool was trained with."""
    today = MetaConfig.from_preset("paper")
    assert today.game.env_config().collision == "contact" and "gae_lambda" not in today.finetune.overrides()
    lever = MetaConfig.from_preset("paper", ["game.collision=players", "finetune.gae_lambda=0.9"])
    assert lever.game.env_config().collision == "players"
    assert lever.finetune.overrides() == {"learning_rate": 0.0005, "gamma": 0.99, "gae_lambda": 0.9}
    with pytest.raises(ValueError, match="unknown collision rule 'walls'"):
        MetaConfig.from_preset("paper", ["game.collision=walls"])
    with pytest.raises(ValueError, match="finetune.gae_lambda=1.5 invalid"):
        MetaConfig.from_preset("paper", ["finetune.gae_lambda=1.5"])


def test_finetune_start_step_continues_a_meta_tracker_or_refuses_a_missing_one(tmp_path, tiny_pool):
    """``finetune.start_step`` picks the tracker to fine-tune (issue 14's longer fine-tunings continue
    the pool's meta tracker); unset, the latest self-play snapshot, as the SPEC's fine-tuning."""
    from sb3_avt.selfplay.trainer import TrackerFinetuner

    base = [f"zoo={tiny_pool.root}", "wandb=disabled"]
    for start, expected in ((None, 100), (150, 150)):
        over = [] if start is None else [f"finetune.start_step={start}"]
        config = MetaConfig.from_preset("quick", [*base, f"run_dir={tmp_path / str(start)}", *over])
        finetuner = TrackerFinetuner(config, progress=False)
        try:
            assert finetuner.state["start_step"] == expected
        finally:
            finetuner.close()
    config = MetaConfig.from_preset("quick", [*base, f"run_dir={tmp_path / 'bad'}", "finetune.start_step=7"])
    with pytest.raises(
        ValueError, match=r"finetune.start_step=7 is not a tracker of .*; valid: null or one of \[100, 150\]"
    ):
        TrackerFinetuner(config, progress=False)
    with pytest.raises(ValueError, match="finetune.start_step=-1 invalid; valid: null or a tracker step"):
        MetaConfig.from_preset("quick", ["finetune.start_step=-1"])


def test_finetune_keep_every_keeps_a_learning_curve_and_resumes_it(tmp_path, tiny_pool):
    """``finetune.keep_every`` keeps the tracker every so many interactions in
    ``run_dir/finetune/curve``; the last one is the meta tracker; a resumed run drops the ones kept
    after its checkpoint and keeps them again."""
    import shutil

    from sb3_avt.selfplay.trainer import TrackerFinetuner

    pool = Zoo.open(shutil.copytree(tiny_pool.root, tmp_path / "pool"))  # the shared one stays as it is
    base = [f"zoo={pool.root}", "wandb=disabled", f"run_dir={tmp_path / 'run'}"]
    base += ["finetune.num_games=2", "tracker.n_steps=16", "tracker.batch_size=32", "finetune.keep_every=32"]

    def finetune(interactions: int, resume: bool):
        config = MetaConfig.from_preset("quick", [*base, f"finetune.interactions={interactions}"])
        finetuner = TrackerFinetuner(config, resume=resume, progress=False)
        try:
            return finetuner.run()
        finally:
            finetuner.close()

    meta = finetune(64, resume=False)
    curve = Zoo.open(tmp_path / "run" / "finetune" / "curve")
    assert [e.step for e in curve.entries("tracker")] == [132, 164] == [100 + 32, meta.step]
    assert curve.get("tracker", 132).metrics["finetune_interactions"] == 32
    kept, final = curve.load_policy(curve.get("tracker", 164)), pool.load_policy(meta)
    for a, b in zip(kept.state_dict().values(), final.state_dict().values(), strict=True):
        assert th.equal(a, b)
    stray = curve.add("tracker", pool.load(meta), 196, run="stray")  # as if kept after the last checkpoint
    pool.remove("tracker", meta.step, run=meta.run)
    finetune(96, resume=True)
    again = curve.get("tracker", 196)
    assert [e.step for e in curve.entries("tracker")] == [132, 164, 196] and again.run != stray.run
    with pytest.raises(ValueError, match="finetune.keep_every=0 invalid; valid: null or a positive int"):
        MetaConfig.from_preset("quick", ["finetune.keep_every=0"])
