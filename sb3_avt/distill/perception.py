"""The dense perception loss of the student (issue 38): where the target is, where the look-alikes are.

The student's only signal in the paper is seven action probabilities a frame. The renderer also
says, for every pixel, what it shows (:mod:`sb3_avt.envs.labels`); this module turns that into a
dense auxiliary loss on the student's recurrent attention, the place that decides what the policy
looks at (UNREAL's and Learning by Cheating's lesson: dense targets from the simulator make a
pixel student learn many times faster).

- :class:`PerceptionHead`: a 1x1 convolution from the ConvLSTM's hidden map ``(C, S, S)`` to two
  logit maps, target and distractor. It lives beside the student (in the learner), not in it: the
  student's parameters, its saved ``.zip`` and its ``predict`` are those of the paper's network
  whatever the weight.
- :func:`capture_attention_state`: collects the ConvLSTM hidden maps of a forward pass (a forward
  hook on the attention convolution, whose input they are), removed when the pass is done.
- :func:`downsample_labels`: the labels at the map's resolution, as the share of each cell's pixels
  that show the target and a distractor.
- :class:`PerceptionLoss`: BCE (+ ``dice`` times a soft Dice) over the valid steps; its
  :meth:`~PerceptionLoss.figures` add the soft IoU of the target map.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import torch as th
from torch import nn
from torch.nn import functional

from sb3_avt.envs.labels import DISTRACTOR, TARGET
from sb3_avt.policies.visual import RecurrentAttentionCore

#: The classes the head predicts, one map each, in this order.
PERCEIVED = (TARGET, DISTRACTOR)


class PerceptionHead(nn.Module):
    """1x1 convolution: ConvLSTM hidden maps ``(N, C, S, S)`` -> target and distractor logits ``(N, 2, S, S)``."""

    def __init__(self, channels: int) -> None:
        super().__init__()
        self.conv = nn.Conv2d(channels, len(PERCEIVED), 1)

    def forward(self, hidden: th.Tensor) -> th.Tensor:
        return self.conv(hidden)


@contextmanager
def capture_attention_state(core: RecurrentAttentionCore) -> Iterator[list[th.Tensor]]:
    """Within the block, every forward pass of ``core`` appends its ConvLSTM hidden maps
    ``(T * N, C, S, S)`` (step-major: row ``t * N + n``) to the yielded list.

    Raises:
        ValueError: ``core`` has no attention branch (the "w/o recurrent attention" ablation).
    """
    if not core.attention:
        raise ValueError("the student has no ConvLSTM attention (attention=False): nothing to perceive with")
    maps: list[th.Tensor] = []
    handle = core.attention_conv.register_forward_hook(lambda _m, inputs, _out: maps.append(inputs[0]))
    try:
        yield maps
    finally:
        handle.remove()


def downsample_labels(labels: th.Tensor, side: int) -> th.Tensor:
    """``(N, H, W)`` uint8 class maps -> ``(N, 2, side, side)`` float: each cell's share of target
    and of distractor pixels (adaptive average pooling of the one-hot classes)."""
    one_hot = th.stack([labels == k for k in PERCEIVED], dim=1).float()
    return functional.adaptive_avg_pool2d(one_hot, side)


class PerceptionLoss:
    """The head, its Adam optimizer and the loss (see the module docstring).

    Args:
        channels: the ConvLSTM's hidden channels (``student.lstm_actor.conv_lstm_channels``).
        weight: the loss's weight beside the KL (> 0).
        dice: weight of the soft Dice term inside it (0: BCE alone).
        learning_rate, adam_eps: the head's Adam (the learner passes the student's).
        device: where the head lives.
    """

    def __init__(
        self,
        channels: int,
        weight: float,
        dice: float = 0.0,
        learning_rate: float = 1e-3,
        adam_eps: float = 1e-8,
        device: th.device | str = "cpu",
    ) -> None:
        if not weight > 0 or dice < 0:
            raise ValueError(f"weight={weight!r} (valid: > 0) or dice={dice!r} (valid: >= 0) invalid")
        self.weight = float(weight)
        self.dice = float(dice)
        self.head = PerceptionHead(channels).to(device)
        self.optimizer = th.optim.Adam(self.head.parameters(), lr=learning_rate, eps=adam_eps)

    def loss(
        self, hidden: th.Tensor, labels: th.Tensor, mask: th.Tensor
    ) -> tuple[th.Tensor, dict[str, float]]:
        """The loss over the valid steps and its figures.

        Args:
            hidden: ``(T * B, C, S, S)`` ConvLSTM hidden maps, step-major (as captured).
            labels: ``(B, T, H, W)`` uint8 label maps.
            mask: ``(B, T)`` bool, the valid steps.

        Returns:
            The unweighted loss and ``{"bce", "dice", "target_iou", "distractor_iou"}``.
        """
        b_size, T = mask.shape
        side = hidden.shape[-1]
        targets = downsample_labels(labels.transpose(0, 1).reshape(T * b_size, *labels.shape[2:]), side)
        valid = mask.transpose(0, 1).reshape(-1).to(hidden.dtype)
        logits = self.head(hidden)
        bce = functional.binary_cross_entropy_with_logits(logits, targets, reduction="none").mean(
            dim=(1, 2, 3)
        )
        count = valid.sum().clamp_min(1.0)
        loss = (bce * valid).sum() / count
        probs = th.sigmoid(logits)
        overlap = (th.minimum(probs, targets) * valid.view(-1, 1, 1, 1)).sum(dim=(0, 2, 3))
        union = (th.maximum(probs, targets) * valid.view(-1, 1, 1, 1)).sum(dim=(0, 2, 3))
        dice = 1.0 - 2.0 * overlap / (overlap + union).clamp_min(1e-6)  # soft Dice per map, batch-wide
        if self.dice > 0:
            loss = loss + self.dice * dice.mean()
        iou = (overlap / union.clamp_min(1e-6)).detach()
        figures = {
            "bce": float((bce * valid).sum().detach() / count),
            "dice": float(dice.mean().detach()),
            "target_iou": float(iou[0]),
            "distractor_iou": float(iou[1]),
        }
        return loss, figures

    def state_dict(self) -> dict[str, Any]:
        """The head's parameters and its optimizer's state (tensors and numbers only)."""
        return {"head": self.head.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.head.load_state_dict(state["head"])
        self.optimizer.load_state_dict(state["optimizer"])
