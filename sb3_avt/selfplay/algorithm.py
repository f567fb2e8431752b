"""The self-play learner: the fast RecurrentPPO with the slot-masked rollout buffer."""

from __future__ import annotations

from gymnasium import spaces

from sb3_avt.policies.fast_recurrent import FastRecurrentPPO
from sb3_avt.selfplay.buffers import SlotMaskedRecurrentDictRolloutBuffer


class SelfPlayPPO(FastRecurrentPPO):
    """``FastRecurrentPPO`` whose Dict-observation buffer keeps dead distractor slots out of the loss.

    sb3-contrib picks its buffer class inside ``_setup_model`` with no hook, so the buffer is
    rebuilt here with the same arguments; for the tracker and target learners, whose slots are
    always live, the result is identical to the stock buffer.
    """

    def _setup_model(self) -> None:
        super()._setup_model()
        if isinstance(self.observation_space, spaces.Dict):
            old = self.rollout_buffer
            self.rollout_buffer = SlotMaskedRecurrentDictRolloutBuffer(
                self.n_steps,
                self.observation_space,
                self.action_space,
                old.hidden_state_shape,
                self.device,
                gamma=self.gamma,
                gae_lambda=self.gae_lambda,
                n_envs=self.n_envs,
            )
