"""A recurrent rollout buffer that keeps dead slots (absent distractors) out of the PPO loss.

``SelfPlayVecEnv`` gives a slot whose distractor is absent this episode an all-zero observation,
whose ``mask`` entry is all zero; no real observation has that (the observer itself is always
present). sb3-contrib's RecurrentPPO already weights every loss term by the ``mask`` of its padded
sequences; this buffer multiplies that padding mask by the slot validity derived from the stored
observations, so a dead step changes neither the policy, value and entropy losses nor the
advantage normalisation. A minibatch with fewer than two live steps is not yielded at all: the
stock ``train`` normalises advantages by their standard deviation over the mask, which is NaN for
one or no entries and would poison the parameters.

Dead sequences are then dropped from the minibatch. Why: a slot is dead for whole episodes, and
sb3-contrib cuts sequences at every episode start, so a dead stretch is always a sequence of its
own, all of whose steps the mask ignores; with 0..4 distractors about half of a distractor
learner's sequences are dead, and the stock batch would still run them through the Bi-GRU, both
LSTMs and the backward pass. Every loss term is a mean over the mask, so dropping them changes no
loss and no gradient (``tests/test_selfplay.py`` pins that against the uncompacted batch).
Everything else is the stock buffer.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np
import torch as th
from sb3_contrib.common.recurrent.buffers import RecurrentDictRolloutBuffer
from sb3_contrib.common.recurrent.type_aliases import RecurrentDictRolloutBufferSamples, RNNStates


def drop_dead_sequences(samples: RecurrentDictRolloutBufferSamples) -> RecurrentDictRolloutBufferSamples:
    """``samples`` without the padded sequences whose mask is zero at every step.

    The batch is sequence-major (``n_seq * max_length`` rows, the LSTM states ``(layers, n_seq,
    hidden)``); a batch with no dead sequence, or with no live one, is returned as it is.
    """
    n_seq = samples.lstm_states.pi[0].shape[1]
    length = samples.mask.shape[0] // n_seq
    live = samples.mask.reshape(n_seq, length).sum(dim=1) > 0
    if bool(live.all()) or not bool(live.any()):
        return samples
    keep = th.nonzero(live).flatten()

    def rows(x: th.Tensor) -> th.Tensor:
        return x.reshape(n_seq, length, *x.shape[1:])[keep].reshape(-1, *x.shape[1:])

    def states(s: tuple[th.Tensor, th.Tensor]) -> tuple[th.Tensor, th.Tensor]:
        return (s[0][:, keep].contiguous(), s[1][:, keep].contiguous())

    return RecurrentDictRolloutBufferSamples(
        observations={k: rows(v) for k, v in samples.observations.items()},
        actions=rows(samples.actions),
        old_values=rows(samples.old_values),
        old_log_prob=rows(samples.old_log_prob),
        advantages=rows(samples.advantages),
        returns=rows(samples.returns),
        lstm_states=RNNStates(states(samples.lstm_states.pi), states(samples.lstm_states.vf)),
        episode_starts=rows(samples.episode_starts),
        mask=rows(samples.mask),
    )


class SlotMaskedRecurrentDictRolloutBuffer(RecurrentDictRolloutBuffer):
    """``RecurrentDictRolloutBuffer`` whose sample mask also drops steps with an all-zero ``mask`` key.

    Args:
        compact: drop the sequences that are dead throughout from each minibatch (same losses and
            gradients, less compute); ``False`` keeps sb3-contrib's batch layout.
        *args, **kwargs: those of ``RecurrentDictRolloutBuffer``.
    """

    def __init__(self, *args, compact: bool = True, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.compact = compact

    def get(self, batch_size: int | None = None) -> Generator[RecurrentDictRolloutBufferSamples, None, None]:
        for samples in super().get(batch_size):
            if float(samples.mask.sum()) >= 2.0:
                yield samples

    def _get_samples(
        self, batch_inds: np.ndarray, env_change: np.ndarray, env=None
    ) -> RecurrentDictRolloutBufferSamples:
        samples = super()._get_samples(batch_inds, env_change, env)
        valid = (self.observations["mask"][batch_inds].sum(axis=-1) > 0).astype(np.float32)
        samples = samples._replace(mask=samples.mask * self.pad_and_flatten(valid))
        return drop_dead_sequences(samples) if self.compact else samples
