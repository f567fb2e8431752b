"""Networks as SB3 features extractors and recurrent policies.

- :mod:`~sb3_avt.policies.meta`: the meta policies' Bi-GRU pose-sequence extractor and their
  ``policy_kwargs`` (SPEC section 4).
- :mod:`~sb3_avt.policies.fast_recurrent`: recurrent actor-critic policies whose training pass runs
  each LSTM once per minibatch instead of once per time step.
- :mod:`~sb3_avt.policies.visual`: the visual tracker (ConvNet, ConvLSTM recurrent attention,
  LSTM(256)) as a recurrent actor-critic policy (SPEC section 5).
"""

from sb3_avt.policies.fast_recurrent import (
    FastCnnLstmPolicy,
    FastMlpLstmPolicy,
    FastMultiInputLstmPolicy,
    FastRecurrentActorCriticCnnPolicy,
    FastRecurrentActorCriticPolicy,
    FastRecurrentMultiInputActorCriticPolicy,
    FastRecurrentPPO,
    fused_lstm_sequence,
)
from sb3_avt.policies.meta import META_ROLES, PoseSequenceExtractor, meta_policy_kwargs, widen_inputs
from sb3_avt.policies.visual import (
    VALID_IMAGE_SIZES,
    RecurrentAttentionCore,
    TrackerCNN,
    VisualLstmPolicy,
    VisualTrackerPolicy,
)

__all__ = [
    "META_ROLES",
    "FastCnnLstmPolicy",
    "FastMlpLstmPolicy",
    "FastMultiInputLstmPolicy",
    "FastRecurrentActorCriticCnnPolicy",
    "FastRecurrentActorCriticPolicy",
    "FastRecurrentMultiInputActorCriticPolicy",
    "FastRecurrentPPO",
    "PoseSequenceExtractor",
    "fused_lstm_sequence",
    "meta_policy_kwargs",
    "VALID_IMAGE_SIZES",
    "RecurrentAttentionCore",
    "TrackerCNN",
    "VisualLstmPolicy",
    "VisualTrackerPolicy",
    "widen_inputs",
]
