"""A recurrent rollout buffer that keeps dead slots (absent distractors) out of the PPO loss.

``SelfPlayVecEnv`` gives a slot whose distractor is absent this episode an all-zero observation,
whose ``mask`` entry is all zero; no real observation has that (the observer itself is always
present). sb3-contrib's RecurrentPPO already weights every loss term by the ``mask`` of its padded
sequences; this buffer multiplies that padding mask by the slot validity derived from the stored
observations, so a dead step changes neither the policy, value and entropy losses nor the
advantage normalisation. A minibatch with fewer than two live steps is not yielded at all: the
stock ``train`` normalises advantages by their standard deviation over the mask, which is NaN for
one or no entries and would poison the parameters. Everything else is the stock buffer.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np
from sb3_contrib.common.recurrent.buffers import RecurrentDictRolloutBuffer
from sb3_contrib.common.recurrent.type_aliases import RecurrentDictRolloutBufferSamples


class SlotMaskedRecurrentDictRolloutBuffer(RecurrentDictRolloutBuffer):
    """``RecurrentDictRolloutBuffer`` whose sample mask also drops steps with an all-zero ``mask`` key."""

    def get(self, batch_size: int | None = None) -> Generator[RecurrentDictRolloutBufferSamples, None, None]:
        for samples in super().get(batch_size):
            if float(samples.mask.sum()) >= 2.0:
                yield samples

    def _get_samples(
        self, batch_inds: np.ndarray, env_change: np.ndarray, env=None
    ) -> RecurrentDictRolloutBufferSamples:
        samples = super()._get_samples(batch_inds, env_change, env)
        valid = (self.observations["mask"][batch_inds].sum(axis=-1) > 0).astype(np.float32)
        return samples._replace(mask=samples.mask * self.pad_and_flatten(valid))
