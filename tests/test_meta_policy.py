"""The meta policies' pose-sequence extractor and their RecurrentPPO configuration."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from sb3_contrib import RecurrentPPO
from torch import nn

from sb3_avt.common.actors import RandomActor
from sb3_avt.envs import MAX_AGENTS, NUM_ACTIONS, SingleAgentEnv, parallel_env, state_space
from sb3_avt.policies.meta import PoseSequenceExtractor, meta_policy_kwargs

th.set_num_threads(1)


def make_obs(lengths: list[int], seed: int = 0, padding: float = 0.0) -> dict[str, th.Tensor]:
    """A batch of grounded-state observations with the given prefix lengths (0: SB3 padding row)."""
    gen = th.Generator().manual_seed(seed)
    batch = len(lengths)
    poses = th.randn(batch, MAX_AGENTS, 5, generator=gen)
    mask = th.zeros(batch, MAX_AGENTS)
    for i, n in enumerate(lengths):
        mask[i, :n] = 1.0
        poses[i, n:] = padding
    action = th.zeros(batch, NUM_ACTIONS)
    action[th.arange(batch), th.randint(NUM_ACTIONS, (batch,), generator=gen)] = 1.0
    return {"poses": poses, "mask": mask, "tracker_action": action}


@pytest.fixture(params=[False, True], ids=["tracker", "with_action"])
def extractor(request: pytest.FixtureRequest) -> PoseSequenceExtractor:
    th.manual_seed(0)
    return PoseSequenceExtractor(state_space(), use_tracker_action=request.param)


@pytest.mark.parametrize("use_tracker_action, dim", [(False, 128), (True, 135)])
def test_features_dim_and_shape(use_tracker_action: bool, dim: int) -> None:
    ext = PoseSequenceExtractor(state_space(), use_tracker_action=use_tracker_action)
    assert ext.features_dim == dim
    out = ext(make_obs([2, 3, 6, 4, 5]))
    assert out.shape == (5, dim)
    assert out.dtype == th.float32


def test_tracker_action_is_appended() -> None:
    ext = PoseSequenceExtractor(state_space(), use_tracker_action=True)
    obs = make_obs([2, 5, 6])
    with th.no_grad():
        out = ext(obs)
    assert th.equal(out[:, 128:], obs["tracker_action"])


@pytest.mark.parametrize("lengths", [[4, 4, 4], [2, 3, 4, 5, 6, 0]], ids=["same_length", "mixed"])
def test_padding_rows_never_change_the_features(extractor: PoseSequenceExtractor, lengths: list[int]) -> None:
    with th.no_grad():
        zeros = extractor(make_obs(lengths, padding=0.0))
        junk = extractor(make_obs(lengths, padding=123.0))
    # An all-zero mask (SB3's between-sequence padding, ignored by the loss) reads row 0 as length 1.
    real = th.tensor(lengths) > 0
    assert th.equal(zeros[real], junk[real])


def test_mixed_lengths_in_one_batch_match_each_alone(extractor: PoseSequenceExtractor) -> None:
    lengths = [2, 6, 3, 5, 4, 2, 6]
    obs = make_obs(lengths, seed=1)
    with th.no_grad():
        batched = extractor(obs)
        alone = th.cat([extractor({k: v[i : i + 1] for k, v in obs.items()}) for i in range(len(lengths))])
    th.testing.assert_close(batched, alone, atol=1e-5, rtol=0.0)  # tanh-bounded: 1e-5 is float32 noise x 100


def test_features_are_forward_last_valid_and_backward_at_row_0() -> None:
    """The documented choice: [forward GRU after row n-1, backward GRU after running n-1 .. 0]."""
    th.manual_seed(0)
    ext = PoseSequenceExtractor(state_space())
    forward, backward = nn.GRU(5, 64, batch_first=True), nn.GRU(5, 64, batch_first=True)
    for name in ("weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"):
        getattr(forward, name).data.copy_(getattr(ext.gru, name))
        getattr(backward, name).data.copy_(getattr(ext.gru, name + "_reverse"))
    lengths = [2, 4, 6]
    obs = make_obs(lengths, seed=2, padding=7.0)
    with th.no_grad():
        out = ext(obs)
        for i, n in enumerate(lengths):
            rows = obs["poses"][i : i + 1, :n]
            _, h_fwd = forward(rows)
            _, h_bwd = backward(rows.flip(1))
            th.testing.assert_close(out[i], th.cat([h_fwd[0, 0], h_bwd[0, 0]]), atol=1e-5, rtol=0.0)


def test_order_tells_target_from_distractor() -> None:
    ext = PoseSequenceExtractor(state_space())
    obs = make_obs([4], seed=3)
    swapped = {k: v.clone() for k, v in obs.items()}
    swapped["poses"][0, [1, 2]] = obs["poses"][0, [2, 1]]
    with th.no_grad():
        assert not th.allclose(ext(obs), ext(swapped))


def test_all_zero_padding_observation_is_finite(extractor: PoseSequenceExtractor) -> None:
    with th.no_grad():
        out = extractor(make_obs([0, 0, 3]))
    assert th.isfinite(out).all()


def test_extractor_rejects_bad_spaces() -> None:
    with pytest.raises(TypeError, match="Dict"):
        PoseSequenceExtractor(spaces.Box(0, 1, (6, 5)))  # type: ignore[arg-type]
    no_action = spaces.Dict({k: v for k, v in state_space().spaces.items() if k != "tracker_action"})
    with pytest.raises(ValueError, match="tracker_action"):
        PoseSequenceExtractor(no_action, use_tracker_action=True)
    PoseSequenceExtractor(no_action)  # the tracker does not need it


def test_meta_policy_kwargs() -> None:
    assert meta_policy_kwargs("tracker")["features_extractor_kwargs"]["use_tracker_action"] is False
    for role in ("target", "distractor"):
        assert meta_policy_kwargs(role)["features_extractor_kwargs"]["use_tracker_action"] is True
    kwargs = meta_policy_kwargs("tracker")
    kwargs["net_arch"].append(64)
    assert meta_policy_kwargs("tracker")["net_arch"] == []
    with pytest.raises(ValueError, match="valid"):
        meta_policy_kwargs("student")


def _role_env(role: str) -> SingleAgentEnv:
    rng = np.random.default_rng(0)
    if role == "tracker":
        game = parallel_env(num_distractors=(0, 4), scripted=("target", "distractor"))
        return SingleAgentEnv(game, "tracker")
    game = parallel_env(num_distractors=(0, 4), scripted=("distractor",))
    return SingleAgentEnv(game, "target", opponents={"tracker": RandomActor(rng, NUM_ACTIONS)})


@pytest.mark.parametrize("role", ["tracker", "target"])
def test_recurrent_ppo_learns_with_the_meta_network(role: str) -> None:
    model = RecurrentPPO(
        "MultiInputLstmPolicy",
        _role_env(role),
        n_steps=128,
        batch_size=64,
        n_epochs=2,
        policy_kwargs=meta_policy_kwargs(role),
        seed=0,
        device="cpu",
    )
    policy = model.policy
    dim = 128 if role == "tracker" else 135
    assert isinstance(policy.features_extractor, PoseSequenceExtractor)
    assert policy.features_dim == dim
    assert (policy.lstm_actor.input_size, policy.lstm_actor.hidden_size) == (dim, 128)
    assert policy.lstm_critic is not None
    assert (policy.action_net.in_features, policy.action_net.out_features) == (128, NUM_ACTIONS)
    assert (policy.value_net.in_features, policy.value_net.out_features) == (128, 1)
    before = [p.detach().clone() for p in policy.parameters()]
    model.learn(total_timesteps=256)
    assert model.num_timesteps == 256
    after = list(policy.parameters())
    assert all(th.isfinite(p).all() for p in after)
    assert any(not th.equal(b, a) for b, a in zip(before, after, strict=True))
