"""The visual tracker policy: shapes, recurrent state handling, RecurrentPPO training, save/load, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.type_aliases import RNNStates
from stable_baselines3.common.vec_env import DummyVecEnv, VecTransposeImage

from sb3_avt.envs import SingleAgentEnv, parallel_env
from sb3_avt.policies.visual import VALID_IMAGE_SIZES, TrackerCNN, VisualTrackerPolicy

th.set_num_threads(1)

IMAGE_CHW = spaces.Box(0, 255, (3, 120, 120), np.uint8)
ACTIONS = spaces.Discrete(7)
N_SEQ, T = 2, 5
LSTM, CONV_STATE = 256, 128 * 10 * 10


def make_policy(attention: bool = True, seed: int = 0, **kwargs) -> VisualTrackerPolicy:
    th.manual_seed(seed)
    return VisualTrackerPolicy(IMAGE_CHW, ACTIONS, lambda _: 1e-4, attention=attention, **kwargs)


def tracker_env(observation: str = "image", image_size: int = 120) -> SingleAgentEnv:
    game = parallel_env(
        num_distractors=2, observation=observation, image_size=image_size, scripted=("target", "distractor")
    )
    return SingleAgentEnv(game, "tracker")


def batch(seed: int = 0) -> tuple[th.Tensor, th.Tensor]:
    """Images ``(N, T, 3, 120, 120)`` (raw 0..255 floats, as SB3 hands them over) and actions ``(N, T)``."""
    gen = th.Generator().manual_seed(seed)
    obs = th.randint(0, 256, (N_SEQ, T, 3, 120, 120), generator=gen).float()
    return obs, th.randint(0, 7, (N_SEQ, T), generator=gen)


def random_state(policy: VisualTrackerPolicy, seed: int = 1) -> tuple[th.Tensor, th.Tensor]:
    gen = th.Generator().manual_seed(seed)
    size = policy.lstm_actor.hidden_size
    return 0.5 * th.randn(1, N_SEQ, size, generator=gen), 0.5 * th.randn(1, N_SEQ, size, generator=gen)


def step_by_step(policy, obs, actions, starts, states):
    """Per-step calls, as in a rollout: log-probs, values ``(N, T)`` and the final state."""
    log_probs, values = [], []
    with th.no_grad():
        for t in range(obs.shape[1]):
            dist, new_states = policy.get_distribution(obs[:, t], states, starts[:, t])
            values.append(policy.predict_values(obs[:, t], states, starts[:, t]).squeeze(-1))
            log_probs.append(dist.log_prob(actions[:, t]))
            states = new_states
    return th.stack(log_probs, 1), th.stack(values, 1), states


def whole_sequence(policy, obs, actions, starts, states):
    """One training-style call over the padded batch (sequence-major), as RecurrentPPO.train makes."""
    n, t = actions.shape
    with th.no_grad():
        values, log_probs, _ = policy.evaluate_actions(
            obs.reshape(n * t, *obs.shape[2:]),
            actions.reshape(-1),
            RNNStates(states, states),
            starts.reshape(-1),
        )
    return log_probs.reshape(n, t), values.reshape(n, t)


def count_core_calls(policy: VisualTrackerPolicy) -> list[int]:
    calls = [0]
    policy.lstm_actor.register_forward_hook(lambda *_: calls.__setitem__(0, calls[0] + 1))
    return calls


@pytest.mark.parametrize("attention", [True, False])
def test_shapes_and_state_size(attention: bool) -> None:
    policy = make_policy(attention)
    core = policy.lstm_actor
    assert policy.features_dim == CONV_STATE and core.input_size == CONV_STATE
    assert core.hidden_size == LSTM + (CONV_STATE if attention else 0) and core.num_layers == 1
    assert policy.action_net.in_features == LSTM and policy.value_net.in_features == LSTM
    obs, _ = batch()
    states = (th.zeros(1, N_SEQ, core.hidden_size),) * 2
    with th.no_grad():
        actions, values, log_probs, new = policy(obs[:, 0], RNNStates(states, states), th.ones(N_SEQ))
    assert actions.shape == (N_SEQ,) and values.shape == (N_SEQ, 1) and log_probs.shape == (N_SEQ,)
    assert new.pi[0].shape == new.pi[1].shape == new.vf[0].shape == (1, N_SEQ, core.hidden_size)
    if attention:  # the ConvLSTM part of the state is really written
        assert new.pi[0][..., LSTM:].abs().sum() > 0 and new.pi[1][..., LSTM:].abs().sum() > 0


def test_attention_switch_changes_parameters() -> None:
    with_att, without = make_policy(True), make_policy(False)
    n_with, n_without = (sum(p.numel() for p in pol.parameters()) for pol in (with_att, without))
    # ConvLSTM: 2 convs 128 -> 512 with 5x5 kernels (one bias); attention conv 128 -> 16 (1x1).
    assert n_with - n_without == 2 * 128 * 512 * 25 + 512 + 128 * 16 + 16
    assert not hasattr(without.lstm_actor, "conv_lstm_input")


@pytest.mark.parametrize("attention", [True, False])
def test_whole_sequence_matches_step_by_step_fused_path(attention: bool) -> None:
    """Sequence 0 starts an episode (state reset), sequence 1 continues from a stored state."""
    policy = make_policy(attention)
    obs, actions = batch()
    starts = th.zeros(N_SEQ, T)
    starts[0, 0] = 1.0
    states = random_state(policy)
    ref_lp, ref_v, ref_states = step_by_step(policy, obs, actions, starts, states)
    calls = count_core_calls(policy)
    log_probs, values = whole_sequence(policy, obs, actions, starts, states)
    assert calls[0] == 1  # one core call for the whole batch: the fused path
    th.testing.assert_close(log_probs, ref_lp, atol=1e-4, rtol=1e-4)
    th.testing.assert_close(values, ref_v, atol=1e-4, rtol=1e-4)
    with th.no_grad():
        flat = obs.reshape(N_SEQ * T, *obs.shape[2:])
        *_, final = policy(flat, RNNStates(states, states), starts.reshape(-1), deterministic=True)
    for got, want in zip(final.pi, ref_states, strict=True):
        th.testing.assert_close(got, want, atol=1e-4, rtol=1e-4)


def test_episode_start_mid_sequence_resets_convlstm_state() -> None:
    """A start inside a sequence (stock per-step loop) resets h and c, ConvLSTM part included."""
    policy = make_policy()
    obs, actions = batch(seed=2)
    starts = th.zeros(N_SEQ, T)
    starts[0, 3] = 1.0
    states = random_state(policy)
    ref_lp, ref_v, _ = step_by_step(policy, obs, actions, starts, states)
    calls = count_core_calls(policy)
    log_probs, values = whole_sequence(policy, obs, actions, starts, states)
    assert calls[0] == T
    th.testing.assert_close(log_probs, ref_lp, atol=1e-4, rtol=1e-4)
    th.testing.assert_close(values, ref_v, atol=1e-4, rtol=1e-4)
    # After the start, sequence 0 equals a fresh run from zeros on its remaining frames.
    zeros = (th.zeros_like(states[0][:, :1]),) * 2
    fresh_lp, fresh_v = whole_sequence(policy, obs[:1, 3:], actions[:1, 3:], th.zeros(1, T - 3), zeros)
    th.testing.assert_close(log_probs[:1, 3:], fresh_lp, atol=1e-4, rtol=1e-4)
    th.testing.assert_close(values[:1, 3:], fresh_v, atol=1e-4, rtol=1e-4)


def test_convlstm_state_is_used_and_reset_at_start() -> None:
    policy = make_policy()
    obs, actions = batch(seed=3)
    zeros = (th.zeros(1, N_SEQ, policy.lstm_actor.hidden_size),) * 2
    conv_only = tuple(s.clone() for s in random_state(policy))
    for s in conv_only:
        s[..., :LSTM] = 0.0  # only the ConvLSTM part of the state is non-zero
    no_start, starts = th.zeros(N_SEQ, T), th.zeros(N_SEQ, T)
    starts[:, 0] = 1.0
    fresh_lp, fresh_v = whole_sequence(policy, obs, actions, no_start, zeros)
    carried_lp, _ = whole_sequence(policy, obs, actions, no_start, conv_only)
    reset_lp, reset_v = whole_sequence(policy, obs, actions, starts, conv_only)
    assert not th.allclose(carried_lp, fresh_lp, atol=1e-6)  # the ConvLSTM state matters
    th.testing.assert_close(reset_lp, fresh_lp, atol=1e-4, rtol=1e-4)
    th.testing.assert_close(reset_v, fresh_v, atol=1e-4, rtol=1e-4)


@pytest.mark.parametrize("detach_critic", [False, True])
def test_value_loss_reaches_the_core_unless_detached(detach_critic: bool) -> None:
    policy = make_policy(detach_critic=detach_critic)
    obs, actions = batch()
    states = (th.zeros(1, N_SEQ, policy.lstm_actor.hidden_size),) * 2
    values, _, _ = policy.evaluate_actions(
        obs[:, :2].reshape(-1, 3, 120, 120),
        actions[:, :2].reshape(-1),
        RNNStates(states, states),
        th.zeros(4),
    )
    values.sum().backward()
    grads = [p.grad for p in [*policy.lstm_actor.parameters(), *policy.features_extractor.parameters()]]
    reached = any(g is not None and g.abs().sum() > 0 for g in grads)
    assert reached is not detach_critic
    assert policy.value_net.weight.grad.abs().sum() > 0


def test_channels_last_space_gives_same_outputs() -> None:
    chw = make_policy()
    hwc = VisualTrackerPolicy(spaces.Box(0, 255, (120, 120, 3), np.uint8), ACTIONS, lambda _: 1e-4)
    hwc.load_state_dict(chw.state_dict())
    obs, actions = batch()
    states = random_state(chw)
    starts = th.zeros(N_SEQ, T)
    want = whole_sequence(chw, obs, actions, starts, states)
    got = whole_sequence(hwc, obs.permute(0, 1, 3, 4, 2), actions, starts, states)
    for g, w in zip(got, want, strict=True):
        th.testing.assert_close(g, w, atol=1e-4, rtol=1e-4)


@pytest.fixture(scope="module")
def trained() -> RecurrentPPO:
    """RecurrentPPO on the real image env (SB3 wraps it in VecTransposeImage), 64 steps."""
    model = RecurrentPPO(
        VisualTrackerPolicy,
        DummyVecEnv([tracker_env]),
        n_steps=16,
        batch_size=16,
        n_epochs=1,
        seed=0,
        device="cpu",
    )
    before = [p.detach().clone() for p in model.policy.features_extractor.parameters()]
    model.learn(total_timesteps=64)
    model.cnn_moved = any(  # type: ignore[attr-defined]
        not th.equal(a, b) for a, b in zip(before, model.policy.features_extractor.parameters(), strict=True)
    )
    return model


def test_recurrent_ppo_learns_on_image_env(trained: RecurrentPPO) -> None:
    assert isinstance(trained.get_env(), VecTransposeImage)
    assert trained.policy.observation_space.shape == (3, 120, 120)
    assert trained.num_timesteps == 64
    assert trained.rollout_buffer.hidden_states_pi.shape[-1] == LSTM + CONV_STATE
    assert trained.cnn_moved  # the ConvNet is trained end to end


def test_recurrent_ppo_on_teacher_student_env_reads_image_only() -> None:
    env = DummyVecEnv([lambda: tracker_env("both")])
    model = RecurrentPPO(VisualTrackerPolicy, env, n_steps=8, batch_size=8, n_epochs=1, seed=0, device="cpu")
    assert isinstance(model.policy.features_extractor, TrackerCNN)
    assert model.policy.features_extractor.image_key == "image"
    model.learn(total_timesteps=8)
    obs = env.reset()
    action, state = model.predict(obs, episode_start=np.ones(1, dtype=bool))
    assert action.shape == (1,) and state[0].shape == (1, 1, LSTM + CONV_STATE)


def test_save_load_round_trip(trained: RecurrentPPO, tmp_path: Path) -> None:
    env = trained.get_env()
    obs = env.reset()
    trained.save(tmp_path / "visual")
    loaded = RecurrentPPO.load(tmp_path / "visual", device="cpu")
    trained.policy.save(str(tmp_path / "policy.pt"))
    policy_only = VisualTrackerPolicy.load(str(tmp_path / "policy.pt"), device="cpu")
    assert isinstance(loaded.policy, VisualTrackerPolicy) and loaded.policy.attention
    state, start = None, np.ones(1, dtype=bool)
    for _ in range(3):
        want, want_state = trained.predict(obs, state=state, episode_start=start, deterministic=True)
        for other in (loaded, policy_only):
            got, got_state = other.predict(obs, state=state, episode_start=start, deterministic=True)
            np.testing.assert_array_equal(got, want)
            np.testing.assert_allclose(got_state[0], want_state[0], atol=1e-6)
            np.testing.assert_allclose(got_state[1], want_state[1], atol=1e-6)
        obs, _, _, _ = env.step(want)
        state, start = want_state, np.zeros(1, dtype=bool)


@pytest.mark.parametrize("shape", [(3, 56, 56), (3, 120, 128), (48, 48, 3), (4, 120, 120)])
def test_bad_image_size_is_refused(shape: tuple[int, int, int]) -> None:
    with pytest.raises(ValueError, match=r"image|channels") as err:
        VisualTrackerPolicy(spaces.Box(0, 255, shape, np.uint8), ACTIONS, lambda _: 1e-4)
    if shape[0] == 3 or shape[-1] == 3:
        side = [s for s in shape if s != 3]
        assert f"{side[0]}x{side[1]}" in str(err.value) and "59..512" in str(err.value)


def test_bad_env_image_size_and_options_are_refused() -> None:
    assert 120 in VALID_IMAGE_SIZES and 84 in VALID_IMAGE_SIZES and 58 not in VALID_IMAGE_SIZES
    with pytest.raises(ValueError, match="48x48"):
        RecurrentPPO(
            VisualTrackerPolicy, DummyVecEnv([lambda: tracker_env(image_size=48)]), n_steps=8, device="cpu"
        )
    with pytest.raises(ValueError, match="kernel_size be odd"):
        make_policy(conv_lstm_kernel=4)
    with pytest.raises(ValueError, match="attention_channels must divide 128"):
        make_policy(attention_channels=12)
    with pytest.raises(ValueError, match="no 'pixels' key"):
        TrackerCNN(spaces.Dict({"image": IMAGE_CHW}), image_key="pixels")
    with pytest.raises(ValueError, match="shared_lstm"):
        make_policy(shared_lstm=False, enable_critic_lstm=True)


@pytest.mark.parametrize("side", [64, 84, 120])
def test_the_head_adapts_to_the_image_side_and_the_convlstm_width(side: int) -> None:
    """Smaller images give a smaller map; the ConvLSTM's width and kernel set the state size."""
    th.manual_seed(0)
    space = spaces.Box(0, 255, (3, side, side), np.uint8)
    policy = VisualTrackerPolicy(
        space, ACTIONS, lambda _: 1e-3, conv_lstm_channels=8, conv_lstm_kernel=3, lstm_hidden_size=32
    )
    map_side = policy.features_extractor.map_side
    assert map_side == {64: 3, 84: 6, 120: 10}[side]
    assert policy.lstm_actor.hidden_size == 32 + 8 * map_side**2
    obs = th.randint(0, 256, (N_SEQ * T, 3, side, side)).float()
    starts = th.zeros(N_SEQ * T)
    starts[::T] = 1.0
    zeros = th.zeros(1, N_SEQ, policy.lstm_actor.hidden_size)
    dist, (h, _) = policy.get_distribution(obs, (zeros, zeros), starts)
    assert dist.distribution.probs.shape == (N_SEQ * T, 7) and h.shape == zeros.shape
    got = dist.log_prob(th.zeros(N_SEQ * T, dtype=th.long)).reshape(N_SEQ, T)  # (SB3's dist is reused)
    # the fused sequence call equals stepping, at this shape too
    steps = obs.reshape(N_SEQ, T, 3, side, side)
    want, _, want_state = step_by_step(
        policy, steps, th.zeros(N_SEQ, T, dtype=th.long), starts.reshape(N_SEQ, T), (zeros, zeros)
    )
    th.testing.assert_close(got, want, atol=1e-5, rtol=1e-4)
    th.testing.assert_close(h, want_state[0], atol=1e-5, rtol=1e-4)
    # the shape survives SB3's constructor round trip (what the zoo stores)
    kwargs = policy._get_constructor_parameters()
    assert (kwargs["conv_lstm_channels"], kwargs["conv_lstm_kernel"]) == (8, 3)
