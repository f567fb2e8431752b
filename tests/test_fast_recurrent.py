"""The fused-LSTM recurrent policies agree with sb3_contrib's stock ones, in rollout and in training."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch as th
from numerics import assert_close_by_norm  # tests/numerics.py
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from sb3_contrib.common.recurrent.type_aliases import RecurrentDictRolloutBufferSamples, RNNStates
from stable_baselines3.common.vec_env import DummyVecEnv
from torch import nn

from sb3_avt.envs import SingleAgentEnv, parallel_env
from sb3_avt.policies.fast_recurrent import (
    FastMultiInputLstmPolicy,
    FastRecurrentPPO,
    fused_lstm_sequence,
)
from sb3_avt.policies.meta import meta_policy_kwargs

th.set_num_threads(1)

N_ENVS, N_STEPS, BATCH = 2, 128, 64


def tracker_env() -> SingleAgentEnv:
    return SingleAgentEnv(parallel_env(num_distractors=(0, 4), scripted=("target", "distractor")), "tracker")


def make_model(policy: str | type, n_steps: int = N_STEPS, seed: int = 0) -> RecurrentPPO:
    return RecurrentPPO(
        policy,
        DummyVecEnv([tracker_env] * N_ENVS),
        n_steps=n_steps,
        batch_size=BATCH,
        n_epochs=1,
        ent_coef=0.01,
        policy_kwargs=meta_policy_kwargs("tracker"),
        seed=seed,
        device="cpu",
    )


def fast_copy(model: RecurrentPPO) -> FastMultiInputLstmPolicy:
    fast = FastMultiInputLstmPolicy(
        model.observation_space, model.action_space, model.lr_schedule, use_sde=False, **model.policy_kwargs
    )
    fast.load_state_dict(model.policy.state_dict())
    return fast


@pytest.fixture(scope="module")
def trained() -> tuple[RecurrentPPO, list[RecurrentDictRolloutBufferSamples]]:
    """A stock model after one rollout + update, and the minibatches of that rollout's buffer."""
    model = make_model("MultiInputLstmPolicy")
    model.learn(total_timesteps=N_ENVS * N_STEPS)
    np.random.seed(0)
    return model, list(model.rollout_buffer.get(BATCH))


def ppo_loss(
    policy: RecurrentActorCriticPolicy, data: RecurrentDictRolloutBufferSamples
) -> tuple[th.Tensor, th.Tensor, th.Tensor, th.Tensor]:
    """RecurrentPPO.train's loss (clip 0.2, ent 0.01, vf 0.5) and the policy outputs it came from."""
    values, log_prob, entropy = policy.evaluate_actions(
        data.observations, data.actions.long().flatten(), data.lstm_states, data.episode_starts
    )
    values = values.flatten()
    mask = data.mask > 1e-8
    adv = (data.advantages - data.advantages[mask].mean()) / (data.advantages[mask].std() + 1e-8)
    ratio = th.exp(log_prob - data.old_log_prob)
    policy_loss = -th.mean(th.min(adv * ratio, adv * th.clamp(ratio, 0.8, 1.2))[mask])
    value_loss = th.mean(((data.returns - values) ** 2)[mask])
    loss = policy_loss - 0.01 * th.mean(entropy[mask]) + 0.5 * value_loss
    return loss, values, log_prob, entropy


def test_training_batches_have_episode_starts_inside(trained) -> None:
    """The fixture exercises what matters: several sequences per batch, some starting an episode."""
    _, batches = trained
    n_seqs = [b.lstm_states.pi[0].shape[1] for b in batches]
    first_steps = [
        b.episode_starts.reshape(n, -1)[:, 0].sum().item() for b, n in zip(batches, n_seqs, strict=True)
    ]
    assert max(n_seqs) > 1
    assert sum(first_steps) >= 2
    # The invariant the fused pass relies on: past its first step a sequence never starts an episode.
    assert all(
        b.episode_starts.reshape(n, -1)[:, 1:].sum() == 0 for b, n in zip(batches, n_seqs, strict=True)
    )


def test_evaluate_actions_and_gradients_match_stock(trained) -> None:
    model, batches = trained
    stock, fast = model.policy, fast_copy(model)
    stock.set_training_mode(True)
    fast.set_training_mode(True)
    for data in batches:
        stock.zero_grad()
        fast.zero_grad()
        loss_s, values_s, logp_s, ent_s = ppo_loss(stock, data)
        loss_f, values_f, logp_f, ent_f = ppo_loss(fast, data)
        mask = data.mask > 1e-8
        for a, b in ((values_s, values_f), (logp_s, logp_f), (ent_s, ent_f)):
            th.testing.assert_close(b[mask], a[mask], atol=1e-5, rtol=1e-5)
        th.testing.assert_close(loss_f, loss_s, atol=1e-5, rtol=1e-5)
        loss_s.backward()
        loss_f.backward()
        grads_s = dict(stock.named_parameters())
        for name, p in fast.named_parameters():
            assert p.grad is not None, name
            assert_close_by_norm(p.grad, grads_s[name].grad, rel=1e-4, msg=name)


def test_reset_inside_a_sequence_falls_back_to_the_stock_loop(trained) -> None:
    model, batches = trained
    data = next(b for b in batches if b.lstm_states.pi[0].shape[1] == 1)
    starts = data.episode_starts.clone()
    starts[len(starts) // 2] = 1.0
    stock, fast = model.policy, fast_copy(model)
    with th.no_grad():
        out_s = stock.evaluate_actions(
            data.observations, data.actions.long().flatten(), data.lstm_states, starts
        )
        out_f = fast.evaluate_actions(
            data.observations, data.actions.long().flatten(), data.lstm_states, starts
        )
    for a, b in zip(out_s, out_f, strict=True):
        assert th.equal(a, b)


def test_fused_sequence_matches_stock_on_random_sequences() -> None:
    th.manual_seed(0)
    lstm = nn.LSTM(8, 16)
    n_seq, length = 4, 7
    features = th.randn(n_seq * length, 8)
    states = (th.randn(1, n_seq, 16), th.randn(1, n_seq, 16))
    starts = th.zeros(n_seq, length)
    starts[[0, 2], 0] = 1.0
    starts = starts.flatten()
    out_s, (h_s, c_s) = RecurrentActorCriticPolicy._process_sequence(features, states, starts, lstm)
    out_f, (h_f, c_f) = fused_lstm_sequence(features, states, starts, lstm)
    for a, b in ((out_s, out_f), (h_s, h_f), (c_s, c_f)):
        th.testing.assert_close(b, a, atol=1e-6, rtol=1e-5)


def test_rollout_step_is_unchanged(trained) -> None:
    """One step per env (rollout, predict): the same numbers as the stock policy, bit for bit."""
    model, batches = trained
    stock, fast = model.policy, fast_copy(model)
    data = batches[0]
    obs = {k: v[:N_ENVS] for k, v in data.observations.items()}
    gen = th.Generator().manual_seed(1)
    states = RNNStates(*[tuple(th.randn(1, N_ENVS, 128, generator=gen) for _ in range(2)) for _ in range(2)])
    for starts in (th.zeros(N_ENVS), th.tensor([1.0, 0.0])):
        with th.no_grad():
            a_s, v_s, lp_s, st_s = stock(obs, states, starts, deterministic=True)
            a_f, v_f, lp_f, st_f = fast(obs, states, starts, deterministic=True)
        assert th.equal(a_s, a_f) and th.equal(v_s, v_f) and th.equal(lp_s, lp_f)
        for x, y in zip(st_s.pi + st_s.vf, st_f.pi + st_f.vf, strict=True):
            assert th.equal(x, y)


def test_same_seed_gives_the_same_rollout_and_close_parameters() -> None:
    models, starts = [], []
    for policy in ("MultiInputLstmPolicy", FastMultiInputLstmPolicy):
        # Built and trained one after the other: construction re-seeds the global RNGs.
        models.append(make_model(policy, n_steps=64))
        starts.append({name: p.detach().clone() for name, p in models[-1].policy.named_parameters()})
        models[-1].learn(total_timesteps=N_ENVS * 64)
    stock, fast = models
    buf_s, buf_f = stock.rollout_buffer, fast.rollout_buffer
    for key in buf_s.observations:
        assert np.array_equal(buf_s.observations[key], buf_f.observations[key])
    for name in ("actions", "values", "log_probs", "episode_starts"):
        assert np.array_equal(getattr(buf_s, name), getattr(buf_f, name)), name
    # Both start from the same parameters (the same seed); compare what training changed.
    # Adam's first steps scale a near-zero gradient entry by up to lr / eps, so element-wise the two
    # updates differ by float32 noise times 30; their norms agree to far better than 1 %.
    params_s = dict(stock.policy.named_parameters())
    for name, p in fast.policy.named_parameters():
        start = starts[0][name]
        assert th.equal(starts[1][name], start), name
        assert_close_by_norm(p - start, params_s[name] - start, rel=1e-2, msg=name)


def test_save_load_round_trip(tmp_path: Path) -> None:
    model = FastRecurrentPPO(
        "MultiInputLstmPolicy",
        DummyVecEnv([tracker_env]),
        n_steps=32,
        batch_size=32,
        n_epochs=1,
        policy_kwargs=meta_policy_kwargs("tracker"),
        seed=0,
        device="cpu",
    )
    assert isinstance(model.policy, FastMultiInputLstmPolicy)
    model.learn(total_timesteps=32)
    path = tmp_path / "fast.zip"
    model.save(path)
    for loader in (RecurrentPPO, FastRecurrentPPO):
        loaded = loader.load(path, env=DummyVecEnv([tracker_env]), device="cpu")
        assert isinstance(loaded.policy, FastMultiInputLstmPolicy)
        state, loaded_state = model.policy.state_dict(), loaded.policy.state_dict()
        assert state.keys() == loaded_state.keys()
        assert all(th.equal(state[k], loaded_state[k]) for k in state)
        obs = model.env.reset()
        act, lstm = model.predict(obs, deterministic=True)
        act2, lstm2 = loaded.predict(obs, deterministic=True)
        assert np.array_equal(act, act2)
        assert all(np.array_equal(x, y) for x, y in zip(lstm, lstm2, strict=True))
        loaded.learn(total_timesteps=32)  # and it trains on


def test_stock_checkpoint_loads_into_the_fast_policy(tmp_path: Path) -> None:
    model = RecurrentPPO(
        "MultiInputLstmPolicy",
        DummyVecEnv([tracker_env]),
        n_steps=32,
        batch_size=32,
        n_epochs=1,
        policy_kwargs=meta_policy_kwargs("tracker"),
        seed=0,
        device="cpu",
    )
    path = tmp_path / "stock.zip"
    model.save(path)
    loaded = RecurrentPPO.load(path, device="cpu", custom_objects={"policy_class": FastMultiInputLstmPolicy})
    assert isinstance(loaded.policy, FastMultiInputLstmPolicy)
    state = model.policy.state_dict()
    assert all(th.equal(state[k], v) for k, v in loaded.policy.state_dict().items())
