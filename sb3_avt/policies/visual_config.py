"""The sizes of the visual tracker's recurrent core, shared by the DAgger student and the visual RL runs.

One typed config, so that a baseline trained "with the same network as the student" says so by
the same keys (``student.*`` in a distillation config, ``network.*`` in a visual RL one). The
defaults are the paper's (SPEC section 4); the ``cpu`` presets use a lighter ConvLSTM.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sb3_avt.common.validate import require_positive_ints
from sb3_avt.policies.visual import MAP_CHANNELS

__all__ = ["VisualNetConfig"]


@dataclass(frozen=True)
class VisualNetConfig:
    """Sizes of :class:`~sb3_avt.policies.visual.VisualTrackerPolicy`'s recurrent core.

    Attributes:
        lstm_hidden_size: units of the final LSTM (the paper: 256).
        conv_lstm_channels: hidden channels of the ConvLSTM (the paper: 128).
        conv_lstm_kernel: its kernel size, odd (the paper: 5).
        attention_channels: channels of the attention conv, a divisor of 128 (the paper: 16).
        feature_channels: channels of the C1x1 before the LayerNorm (the paper: 16).
    """

    lstm_hidden_size: int = 256
    conv_lstm_channels: int = 128
    conv_lstm_kernel: int = 5
    attention_channels: int = 16
    feature_channels: int = 16

    def validate(self, where: str) -> None:
        """``ValueError`` naming ``<where>.<key>`` for a size the network cannot take."""
        require_positive_ints(
            self,
            "lstm_hidden_size",
            "conv_lstm_channels",
            "conv_lstm_kernel",
            "attention_channels",
            "feature_channels",
            where=where,
        )
        if self.conv_lstm_kernel % 2 == 0 or MAP_CHANNELS % self.attention_channels:
            raise ValueError(
                f"{where}.conv_lstm_kernel={self.conv_lstm_kernel!r} (valid: odd) or {where}.attention_channels="
                f"{self.attention_channels!r} (valid: a divisor of {MAP_CHANNELS}) invalid"
            )

    def policy_kwargs(self) -> dict[str, Any]:
        """The sizes as ``VisualTrackerPolicy`` keyword arguments."""
        return {
            "lstm_hidden_size": self.lstm_hidden_size,
            "conv_lstm_channels": self.conv_lstm_channels,
            "conv_lstm_kernel": self.conv_lstm_kernel,
            "attention_channels": self.attention_channels,
            "feature_channels": self.feature_channels,
        }
