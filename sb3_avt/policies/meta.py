"""Meta policies (stage 1, SPEC section 4): a Bi-GRU over the grounded-state pose sequence.

Every role sees ``sb3_avt.envs.state_space()``: ``poses`` ``(6, 5)`` (rows tracker, target,
distractor_0..3 in the observer's frame), ``mask`` ``(6,)`` (a prefix of ones, one per agent present)
and ``tracker_action`` ``(7,)``. The network of the paper is

    poses[:n] -> Bi-GRU(64) -> 128-d  [+ tracker action one-hot (7) for target and distractors]
              [+ range readings (R) for a tracker given them, issue 14]
              [+ its own motion (3) for a tracker given it, issue 14]
              [+ its egocentric occupancy grid (N x N, flattened) for a tracker given it, issue 39]
              [+ its target memory (4) for a tracker given it, issue 39]
              -> LSTM(128) -> actor Linear(7), critic Linear(1)

:class:`PoseSequenceExtractor` is the part before the LSTM, as an SB3 features extractor; the LSTM
and the heads are those of sb3_contrib's recurrent policies, configured by :func:`meta_policy_kwargs`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence

#: Roles that have a meta policy, and whether each one is told the tracker's action of the step.
META_ROLES: dict[str, bool] = {"tracker": False, "target": True, "distractor": True}


class PoseSequenceExtractor(BaseFeaturesExtractor):
    """Bi-GRU over the valid prefix of the pose sequence, plus (optionally) the tracker's action.

    Only the first ``n = mask.sum()`` rows of ``poses`` are read: the sequence is packed with
    ``pack_padded_sequence`` (or simply sliced, when all rows of the batch have the same length), so
    padding rows never reach the GRU and cannot change the output.
    The feature is ``[h_fwd, h_bwd]``: the forward GRU's hidden state after the last valid row
    ``n - 1`` and the backward GRU's hidden state after it has run from row ``n - 1`` back to row 0.
    Both therefore summarise the whole set of present agents; row 0 (the observer itself) and row 1
    (the target) sit at fixed positions, which is how the order tells the tracker which one is the
    target.

    A row with an all-zero mask (the padding steps SB3's recurrent buffer adds between sequences)
    is read as length 1, so it gets a finite feature that the loss mask then ignores.

    Args:
        observation_space: the grounded-state ``Dict`` space (keys ``poses``, ``mask`` and, when
            ``use_tracker_action``, ``tracker_action``).
        hidden_size: GRU hidden units per direction (the paper: 64, so a 128-d feature).
        use_tracker_action: append the ``tracker_action`` one-hot (target and distractor roles).
        use_ranges: append the ``ranges`` readings (a tracker whose env gives them:
            ``EnvConfig.range_readings``); they come last, so :func:`widen_inputs` can start such a
            policy from one without them.
        use_motion: append the ``motion`` readings (a tracker whose env gives them:
            ``EnvConfig.tracker_motion``), after the range readings, for the same reason.
        use_occupancy: append the ``occupancy`` grid, flattened row by row (``EnvConfig.occupancy_grid``),
            after the motion.
        use_memory: append the ``target_memory`` (``EnvConfig.target_memory``), last.
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        hidden_size: int = 64,
        use_tracker_action: bool = False,
        use_ranges: bool = False,
        use_motion: bool = False,
        use_occupancy: bool = False,
        use_memory: bool = False,
    ) -> None:
        if not isinstance(observation_space, spaces.Dict):
            raise TypeError(
                f"observation_space must be a gymnasium Dict, got {type(observation_space).__name__}"
            )
        needed = (
            ["poses", "mask"]
            + (["tracker_action"] if use_tracker_action else [])
            + (["ranges"] if use_ranges else [])
            + (["motion"] if use_motion else [])
            + (["occupancy"] if use_occupancy else [])
            + (["target_memory"] if use_memory else [])
        )
        missing = [k for k in needed if k not in observation_space.spaces]
        if missing:
            raise ValueError(
                f"observation space lacks keys {missing}; it has {list(observation_space.spaces)}"
            )
        poses_shape = observation_space["poses"].shape
        if len(poses_shape) != 2 or observation_space["mask"].shape != poses_shape[:1]:
            raise ValueError(
                f"poses must be (agents, features) and mask (agents,), got {poses_shape} and "
                f"{observation_space['mask'].shape}"
            )
        if hidden_size < 1:
            raise ValueError(f"hidden_size must be positive, got {hidden_size}")
        action_dim = int(observation_space["tracker_action"].shape[0]) if use_tracker_action else 0
        range_dim = int(observation_space["ranges"].shape[0]) if use_ranges else 0
        motion_dim = int(observation_space["motion"].shape[0]) if use_motion else 0
        occupancy_dim = int(np.prod(observation_space["occupancy"].shape)) if use_occupancy else 0
        memory_dim = int(observation_space["target_memory"].shape[0]) if use_memory else 0
        extra = action_dim + range_dim + motion_dim + occupancy_dim + memory_dim
        super().__init__(observation_space, features_dim=2 * hidden_size + extra)
        self.max_agents, self.pose_features = int(poses_shape[0]), int(poses_shape[1])
        self.use_tracker_action = use_tracker_action
        self.use_ranges = use_ranges
        self.use_motion = use_motion
        self.use_occupancy = use_occupancy
        self.use_memory = use_memory
        self.gru = nn.GRU(self.pose_features, hidden_size, batch_first=True, bidirectional=True)

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:
        """Features ``(batch, 2 * hidden_size [+ 7])`` of a batch of grounded-state observations."""
        poses = observations["poses"]
        # lengths live on the CPU (pack_padded_sequence's contract); clamp keeps SB3's all-zero
        # padding observations legal.
        lengths = observations["mask"].sum(dim=1).round().long().clamp(1, self.max_agents).cpu()
        shortest, longest = int(lengths.min()), int(lengths.max())
        if shortest == longest:
            # One length for the whole batch (every rollout step of a single env, every step of an
            # episode): the valid prefix is a plain slice, and packing would only add overhead.
            _, h_n = self.gru(poses[:, :shortest])
        else:
            packed = pack_padded_sequence(poses, lengths, batch_first=True, enforce_sorted=False)
            _, h_n = self.gru(packed)
        # h_n: (2, batch, hidden), [forward GRU after row n - 1, backward GRU after row 0]
        features = th.cat([h_n[0], h_n[1]], dim=1)
        if self.use_tracker_action:
            features = th.cat([features, observations["tracker_action"]], dim=1)
        if self.use_ranges:
            features = th.cat([features, observations["ranges"]], dim=1)
        if self.use_motion:
            features = th.cat([features, observations["motion"]], dim=1)
        if self.use_occupancy:
            features = th.cat([features, observations["occupancy"].flatten(start_dim=1)], dim=1)
        if self.use_memory:
            features = th.cat([features, observations["target_memory"]], dim=1)
        return features


def meta_policy_kwargs(
    role: str,
    range_readings: int = 0,
    motion: bool = False,
    occupancy_grid: int = 0,
    target_memory: bool = False,
) -> dict[str, Any]:
    """``policy_kwargs`` of a meta policy for sb3_contrib ``RecurrentPPO``'s ``MultiInputLstmPolicy``.

    The same dict fits :class:`~sb3_avt.policies.fast_recurrent.FastMultiInputLstmPolicy`.
    The extractor is shared by actor and critic, and each has its own LSTM(128)
    (``enable_critic_lstm``), followed directly by a linear head (``net_arch=[]``). sb3_contrib's
    ``shared_lstm=True`` would feed the critic a *detached* copy of the actor's LSTM output, so the
    value loss would train neither the LSTM nor the Bi-GRU; the paper's A3C trunk is trained by both
    losses, which a separate critic LSTM on the shared extractor approximates.

    Args:
        role: ``"tracker"``, ``"target"`` or ``"distractor"``; target and distractors also see the
            tracker's action (SPEC section 4: the tracker acts first).
        range_readings: the tracker's env gives it this many range readings (``ranges``), which its
            extractor then reads; ``0`` (the default) for the paper's network.
        motion: the tracker's env gives it its ``motion`` readings, which its extractor then reads.
        occupancy_grid: the cells a side of the tracker's ``occupancy`` grid (``0``: none).
        target_memory: the tracker's env gives it its ``target_memory``.

    Returns:
        A fresh dict, safe to modify.
    """
    if role not in META_ROLES:
        raise ValueError(f"unknown role {role!r}; valid: {list(META_ROLES)}")
    extras = (
        ("range_readings", range_readings, "use_ranges"),
        ("motion", motion, "use_motion"),
        ("occupancy_grid", occupancy_grid, "use_occupancy"),
        ("target_memory", target_memory, "use_memory"),
    )
    for name, value, _ in extras:
        if value and role != "tracker":
            raise ValueError(f"{name}={value} given for role {role!r}; only the tracker reads them")
    extractor: dict[str, Any] = {"hidden_size": 64, "use_tracker_action": META_ROLES[role]}
    for _, value, flag in extras:
        if value:  # absent otherwise, so that every pool's stored kwargs stay as they were
            extractor[flag] = True
    return {
        "features_extractor_class": PoseSequenceExtractor,
        "features_extractor_kwargs": extractor,
        "share_features_extractor": True,
        "lstm_hidden_size": 128,
        "n_lstm_layers": 1,
        "shared_lstm": False,
        "enable_critic_lstm": True,
        "net_arch": [],
        "ortho_init": True,
    }


#: The LSTM input weights that read the extractor's features (actor and critic; the critic's is
#: absent when it shares the actor's LSTM or has none).
_LSTM_INPUTS = ("lstm_actor.weight_ih_l0", "lstm_critic.weight_ih_l0")


#: The optional inputs of a tracker's extractor, in the order its features append them.
EXTRA_INPUTS = ("use_ranges", "use_motion", "use_occupancy", "use_memory")


def extra_inputs(extractor: nn.Module) -> list[str]:
    """The flags of :data:`EXTRA_INPUTS` that ``extractor`` has set (its optional inputs)."""
    return [flag for flag in EXTRA_INPUTS if getattr(extractor, flag, False)]


def widen_inputs(source: nn.Module, target: nn.Module) -> None:
    """Start ``target``, a meta tracker policy whose extractor reads more inputs (range readings,
    its own motion) than ``source``, the same network otherwise: every parameter is copied, and the
    LSTM input columns of the new features (which come last) start at zero, so ``target`` acts and
    values exactly as ``source`` until training teaches it to use them (issue 14: levers tried by
    fine-tuning the pool's trackers instead of retraining the meta stage).

    Raises:
        ValueError: ``target`` reads nothing ``source`` does not, its inputs do not extend
            ``source``'s, or their other shapes differ.
    """
    src_ex, dst_ex = source.features_extractor, target.features_extractor
    have, want = extra_inputs(src_ex), extra_inputs(dst_ex)
    if len(want) <= len(have) or want[: len(have)] != have:
        raise ValueError(
            f"widen_inputs needs a target whose inputs extend the source's; source reads {have}, target {want}"
        )
    wide = src_ex.features_dim
    src, dst = source.state_dict(), target.state_dict()
    if set(src) != set(dst):
        raise ValueError(f"the two policies' parameters differ: {sorted(set(src) ^ set(dst))}")
    out = {}
    for name, value in src.items():
        if name in _LSTM_INPUTS:
            grown = th.zeros_like(dst[name])
            if grown.shape[0] != value.shape[0] or value.shape[1] != wide:
                raise ValueError(f"{name}: shapes {tuple(value.shape)} and {tuple(grown.shape)} do not fit")
            grown[:, :wide] = value
            value = grown
        elif value.shape != dst[name].shape:
            raise ValueError(f"{name}: shapes {tuple(value.shape)} and {tuple(dst[name].shape)} differ")
        out[name] = value
    target.load_state_dict(out)
