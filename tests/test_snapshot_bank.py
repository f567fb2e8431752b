"""The snapshot bank's grouped forward pass against sb3_contrib's own, and its use in self-play."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_avt.common.actors import SB3Actor
from sb3_avt.envs import EnvConfig
from sb3_avt.envs.observations import state_space
from sb3_avt.policies.fast_recurrent import FastRecurrentMultiInputActorCriticPolicy
from sb3_avt.policies.meta import meta_policy_kwargs
from sb3_avt.selfplay.snapshot_bank import BankActor, SnapshotBank, act_many, bankable
from sb3_avt.selfplay.vec_env import SelfPlayVecEnv


def _policy(role: str, seed: int) -> FastRecurrentMultiInputActorCriticPolicy:
    th.manual_seed(seed)
    policy = FastRecurrentMultiInputActorCriticPolicy(
        state_space(), spaces.Discrete(7), lambda _: 1e-3, **meta_policy_kwargs(role)
    )
    with th.no_grad():  # ortho init leaves biases at zero; make them matter
        for p in policy.parameters():
            p.add_(0.1 * th.randn_like(p))
    return policy.eval()


def _batch(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    poses = rng.normal(size=(n, 6, 5)).astype(np.float32)
    lengths = rng.integers(2, 7, size=n)
    lengths[0] = 0  # an all-zero mask (SB3's padding rows) reads as length 1
    mask = (np.arange(6)[None] < lengths[:, None]).astype(np.float32)
    poses *= mask[..., None]
    action = np.eye(7, dtype=np.float32)[rng.integers(7, size=n)]
    return {"poses": poses, "mask": mask, "tracker_action": action}


@pytest.mark.parametrize("role", ["target", "tracker"])
def test_grouped_pass_matches_sb3_per_snapshot(role):
    policies = [_policy(role, s) for s in range(3)]
    bank = SnapshotBank(use_tracker_action=role != "tracker")
    assert [bank.add(p) for p in policies] == [0, 1, 2]
    rng = np.random.default_rng(0)
    n = 17
    obs = _batch(rng, n)
    slots = rng.integers(3, size=n)
    slots[:3] = [2, 0, 2]
    h = rng.normal(size=(n, 128)).astype(np.float32)
    c = rng.normal(size=(n, 128)).astype(np.float32)
    starts = rng.random(n) < 0.3
    logits, (h1, c1) = bank.logits(obs, slots, (h, c), starts)
    for k, policy in enumerate(policies):
        rows = np.flatnonzero(slots == k)
        obs_t, _ = policy.obs_to_tensor({key: v[rows] for key, v in obs.items()})
        state = (th.as_tensor(h[rows])[None], th.as_tensor(c[rows])[None])
        with th.no_grad():
            dist, (h2, c2) = policy.get_distribution(
                obs_t, state, th.as_tensor(starts[rows], dtype=th.float32)
            )
        np.testing.assert_allclose(th.log_softmax(logits[rows], 1), dist.distribution.logits, atol=1e-5)
        np.testing.assert_allclose(h1[rows], h2[0], atol=1e-5)
        np.testing.assert_allclose(c1[rows], c2[0], atol=1e-5)


def test_bank_actor_matches_sb3_actor_over_an_episode():
    policy = _policy("target", 5)
    bank = SnapshotBank(use_tracker_action=True)
    banked, reference = BankActor(bank, bank.add(policy), deterministic=True), SB3Actor(policy, True)
    rng = np.random.default_rng(1)
    for actor in (banked, reference):
        actor.reset(["g0", "g1"])
    for step in range(12):
        batch = _batch(rng, 2)
        batch["mask"][0] = 1.0
        obs = {f"g{j}": {k: v[j] for k, v in batch.items()} for j in range(2)}
        if step == 6:
            for actor in (banked, reference):
                actor.reset(["g1"])
        assert banked.act(obs) == reference.act(obs)


def test_act_many_keeps_actors_apart_and_refuses_mixed_banks():
    bank = SnapshotBank(use_tracker_action=True)
    a, b = (BankActor(bank, bank.add(_policy("target", s)), deterministic=True) for s in (1, 2))
    batch = _batch(np.random.default_rng(2), 3)
    obs = [{k: v[j] for k, v in batch.items()} for j in range(3)]
    out = act_many([(a, {"x": obs[0], "y": obs[1]}), (b, {"x": obs[2]})])
    # the same as asking each snapshot alone, from fresh states
    alone_a, alone_b = (BankActor(bank, actor.slot, deterministic=True) for actor in (a, b))
    assert out == [alone_a.act({"x": obs[0], "y": obs[1]}), alone_b.act({"x": obs[2]})]
    assert set(a._state) == {"x", "y"} and set(b._state) == {"x"}
    other = BankActor(SnapshotBank(use_tracker_action=True), 0)
    with pytest.raises(ValueError, match="one bank"):
        act_many([(a, {"x": obs[0]}), (other, {"x": obs[1]})])
    with pytest.raises(ValueError, match="one bank holds one network layout"):
        bank.add(_policy("tracker", 0))
    with pytest.raises(RuntimeError, match="empty"):
        SnapshotBank(True).logits(batch, np.zeros(3, dtype=int), (np.zeros((3, 128)),) * 2, np.ones(3, bool))
    assert bankable(_policy("distractor", 0)) and not bankable(object())


def test_self_play_with_banked_opponents_follows_the_same_game():
    """Deterministic opponents: banked and plain SB3 actors drive identical trajectories."""
    targets = [_policy("target", s) for s in (3, 4)]
    distractors = [_policy("distractor", s) for s in (5, 6)]
    tracker = _policy("tracker", 7)

    class Alternating:  # team k % 2 in episode k of each game, drawn from a generator like the pool
        def __init__(self, make):
            self.teams = [
                {"target": make(targets[k], "target"), "distractor": make(distractors[k], "d")}
                for k in (0, 1)
            ]

        def draw(self, roles, rng):
            return {r: self.teams[int(rng.integers(2))][r] for r in roles}

    shared = SnapshotBank(True)  # target and distractor snapshots in one bank, as PoolOpponents keeps them
    banks = {"target": shared, "d": shared}
    sources = [
        Alternating(lambda p, r: SB3Actor(p, deterministic=True)),
        Alternating(lambda p, r: BankActor(banks[r], banks[r].add(p), deterministic=True)),
    ]
    trajectories = []
    for source in sources:
        env = SelfPlayVecEnv(
            EnvConfig(num_distractors=(0, 3), max_steps=40), "tracker", source, num_games=3, seed=4
        )
        learner = SB3Actor(tracker, deterministic=True)
        learner.reset([str(g) for g in range(3)])
        obs, poses = env.reset(), []
        for _ in range(90):
            acts = learner.act({str(g): {k: v[g] for k, v in obs.items()} for g in range(3)})
            obs, _, dones, _ = env.step(np.array([acts[str(g)] for g in range(3)]))
            learner.reset([str(g) for g in np.flatnonzero(dones)])
            poses.append(np.concatenate([g.poses.ravel() for g in env.games]))
        env.close()
        trajectories.append(np.concatenate(poses))
    np.testing.assert_allclose(trajectories[0], trajectories[1], atol=1e-9)


def test_vec_env_runs_one_call_per_bank(monkeypatch):
    bank = SnapshotBank(use_tracker_action=True)
    actors = [BankActor(bank, bank.add(_policy("target", s))) for s in range(3)]
    calls = []
    original = SnapshotBank.logits

    def counting(self, *args, **kwargs):
        calls.append(len(args[1]))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(SnapshotBank, "logits", counting)

    class Drawn:
        def draw(self, roles, rng):
            return {r: actors[int(rng.integers(3))] for r in roles}

    env = SelfPlayVecEnv(EnvConfig(num_distractors=0), "tracker", Drawn(), num_games=6, seed=0)
    env.reset()
    calls.clear()
    env.step(np.zeros(6, dtype=int))
    assert calls == [6]  # six games, up to three snapshots: one pass
    env.close()


def test_batched_evaluation_does_not_depend_on_what_ran_before():
    from sb3_avt.evaluation.batched import evaluate_batched

    config = EnvConfig(num_distractors=1, scripted=("target", "distractor"), max_steps=30)
    tracker = _policy("tracker", 3)
    runs = []
    for _ in range(2):
        runs.append(evaluate_batched(SB3Actor(tracker), config, 4, seed=2, num_games=2, progress=False))
        th.rand(17)  # other work drawing from torch's generator in between
    assert runs[0] == runs[1]
    th.manual_seed(11)
    expected = th.rand(3)
    th.manual_seed(11)
    evaluate_batched(SB3Actor(tracker), config, 2, seed=2, num_games=2, progress=False)
    assert th.equal(th.rand(3), expected)  # the caller's generator is left as it was
