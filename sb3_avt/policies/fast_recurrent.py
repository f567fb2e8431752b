"""Recurrent actor-critic policies whose training pass runs each LSTM once over whole sequences.

Why: sb3_contrib's ``RecurrentActorCriticPolicy._process_sequence`` steps the LSTM one time step at a
time in Python as soon as any ``episode_starts`` entry of the batch is set, which in training is
almost every minibatch; that makes ``RecurrentPPO`` several times slower than ``PPO``.

Why one call is exact: ``RecurrentRolloutBuffer._get_samples`` (sb3_contrib
``common/recurrent/buffers.py``) cuts each minibatch into sequences at every episode start and every
env change (``create_sequencers``), pads them at the end to a common length, and stores, per
sequence, the LSTM state that went *into* its first step during the rollout (the buffer records
``_last_lstm_states``, the state before the step). So inside a training batch an episode start can
only be the first step of a sequence, and the stock loop's reset amounts to starting that sequence
from zeros: initial state ``(1 - episode_starts[:, 0]) * stored``. Past the first step nothing is
reset, and the zero-padding at the end never feeds back into valid steps. One ``nn.LSTM`` call from
that initial state gives the same outputs (up to float rounding) and the same gradients.

The fused path is taken only when no sequence has an episode start past its first step; otherwise
(a batch built some other way) the stock loop runs. Calls with sequences of length one, i.e. every
rollout and ``predict`` step, go to the stock code unchanged.

Use ``FastMultiInputLstmPolicy`` (or the Mlp/Cnn variants) as the ``policy`` of an ordinary
``RecurrentPPO``; :class:`FastRecurrentPPO` only maps the stock policy names onto these classes. No
change to the algorithm is needed: its ``train`` already hands the policy whole padded sequences.
"""

from __future__ import annotations

from typing import ClassVar

import torch as th
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.policies import (
    RecurrentActorCriticCnnPolicy,
    RecurrentActorCriticPolicy,
    RecurrentMultiInputActorCriticPolicy,
)
from stable_baselines3.common.policies import BasePolicy
from torch import nn


def fused_lstm_sequence(
    features: th.Tensor,
    lstm_states: tuple[th.Tensor, th.Tensor],
    episode_starts: th.Tensor,
    lstm: nn.LSTM,
) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
    """Drop-in for ``RecurrentActorCriticPolicy._process_sequence``, one LSTM call when possible.

    Args:
        features: ``(n_seq * max_length, features_dim)``, sequence-major (SB3's padded batch).
        lstm_states: ``(h, c)``, each ``(n_layers, n_seq, hidden)``, the state entering each sequence.
        episode_starts: ``(n_seq * max_length,)``, 1.0 where an episode starts (state reset).
        lstm: the LSTM to run.

    Returns:
        The LSTM output ``(n_seq * max_length, hidden)`` and the final ``(h, c)``.
    """
    n_seq = lstm_states[0].shape[1]
    features_sequence = features.reshape((n_seq, -1, lstm.input_size)).swapaxes(0, 1)
    starts = episode_starts.reshape((n_seq, -1)).swapaxes(0, 1)  # (max_length, n_seq)
    if starts.shape[0] == 1 or th.any(starts[1:] != 0.0):
        # Step-by-step calls (rollout, predict) and resets inside a sequence: the stock code.
        return RecurrentActorCriticPolicy._process_sequence(features, lstm_states, episode_starts, lstm)
    keep = (1.0 - starts[0]).view(1, n_seq, 1)
    lstm_output, final_states = lstm(features_sequence, (keep * lstm_states[0], keep * lstm_states[1]))
    return th.flatten(lstm_output.transpose(0, 1), start_dim=0, end_dim=1), final_states


class FastRecurrentActorCriticPolicy(RecurrentActorCriticPolicy):
    """``RecurrentActorCriticPolicy`` (``MlpLstmPolicy``) with the fused training pass.

    Same constructor, parameters and ``state_dict`` as the stock class; see the module docstring.
    """

    _process_sequence = staticmethod(fused_lstm_sequence)


class FastRecurrentActorCriticCnnPolicy(FastRecurrentActorCriticPolicy, RecurrentActorCriticCnnPolicy):
    """``CnnLstmPolicy`` with the fused training pass."""


class FastRecurrentMultiInputActorCriticPolicy(
    FastRecurrentActorCriticPolicy, RecurrentMultiInputActorCriticPolicy
):
    """``MultiInputLstmPolicy`` (dict observations) with the fused training pass."""


FastMlpLstmPolicy = FastRecurrentActorCriticPolicy
FastCnnLstmPolicy = FastRecurrentActorCriticCnnPolicy
FastMultiInputLstmPolicy = FastRecurrentMultiInputActorCriticPolicy


class FastRecurrentPPO(RecurrentPPO):
    """``RecurrentPPO`` whose policy names (``"MultiInputLstmPolicy"``, ...) select the fast policies.

    Nothing else changes: the algorithm, its buffer and its hyper-parameters are sb3_contrib's. The
    subclass only lets configs that name the stock policies get the fused training pass. Saved
    ``.zip`` files record the policy class itself, so a model saved with a fast policy loads with
    it (through ``RecurrentPPO.load`` too); a model saved with a stock policy has the same
    parameters and can be switched over with
    ``RecurrentPPO.load(path, custom_objects={"policy_class": FastMultiInputLstmPolicy})``.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpLstmPolicy": FastMlpLstmPolicy,
        "CnnLstmPolicy": FastCnnLstmPolicy,
        "MultiInputLstmPolicy": FastMultiInputLstmPolicy,
    }
