"""The DAgger learner: truncated BPTT over buffer windows, loss KL(teacher || student), flip augmentation.

One update draws ``B`` windows of ``T`` steps from the :class:`~sb3_avt.distill.buffer.EpisodeBuffer`,
runs the student over each window in one fused call from the window's stored recurrent state
(zeros where the window starts an episode), and minimises the mean over valid steps of
``KL(p_teacher || p_student) = sum_a p_t(a) (log p_t(a) - log p_s(a))`` with Adam (the SPEC:
lr 1e-4). Padding steps past an episode end are masked out.

Stored-state refresh (:meth:`DaggerLearner.refresh_states`): the window-start states kept with each
episode are those of the student that collected it (zeros for teacher-driven episodes collected
without the student's forward pass). Every ``refresh_every`` updates the trainer has the current
student rerun every buffered episode from its start, window by window, and overwrite them, so
truncated BPTT starts from states the current network would have had (the buffer's states go stale
as the network moves; on behaviour-cloning data there are none to start from).

Left-right flip augmentation (half of the windows by default): the images are mirrored horizontally
and the teacher's probabilities remapped with ``FLIP_ACTIONS`` (turning left becomes turning right,
``p'[a] = p[FLIP_ACTIONS[a]]``; the map is an involution, so flipping twice is the identity).
The stored recurrent state is *not* valid for a flipped window: it summarises the unflipped history,
and no symmetry of the network maps it to the state the mirrored history would have produced (the
ConvLSTM map is not equivariant to mirroring and the LSTM(256) state has no spatial layout at all).
So a flipped window starts from a zero state, as if it began an episode, and, with
``flip_burn_in=k``, the loss of its first ``k`` steps is masked when it does not really begin an
episode (the student gets a few steps to build its state before being graded). Windows that do
begin an episode start from zeros anyway, so for them the flip is exact. A window's label maps
(when collected) are mirrored with its images.

Issue 38's options, all off by default (then the update is the paper's, exactly): an
:class:`~sb3_avt.distill.augment.ImageAugment` transforms the student's images after the flip (the
teacher's probabilities and the label maps are not touched), and a
:class:`~sb3_avt.distill.perception.PerceptionLoss` adds ``weight * perception`` to the KL, read
from the ConvLSTM hidden maps of the same forward pass; its head has its own Adam.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import torch as th

from sb3_avt.distill.augment import ImageAugment
from sb3_avt.distill.buffer import EpisodeBuffer, WindowBatch
from sb3_avt.distill.config import LearnerConfig
from sb3_avt.distill.perception import PerceptionLoss, capture_attention_state
from sb3_avt.envs.constants import FLIP_ACTIONS
from sb3_avt.policies.visual import VisualTrackerPolicy


def flip_windows(batch: WindowBatch, flipped: np.ndarray, burn_in: int = 0) -> WindowBatch:
    """A copy of ``batch`` with the windows where ``flipped`` mirrored (see the module docstring).

    Args:
        batch: the windows.
        flipped: ``(B,)`` bool, which windows to mirror.
        burn_in: loss steps masked at the start of flipped windows that start mid-episode.
    """
    flipped = np.asarray(flipped, dtype=bool)
    if flipped.shape != (batch.batch_size,):
        raise ValueError(f"flipped must be ({batch.batch_size},) bool, got shape {flipped.shape}")
    images = batch.images.copy()
    probs = batch.teacher_probs.copy()
    actions, student_actions = batch.actions.copy(), batch.student_actions.copy()
    starts, mask = batch.episode_starts.copy(), batch.mask.copy()
    h, c = (s.copy() for s in batch.states)
    images[flipped] = images[flipped][:, :, :, ::-1]  # (B, T, H, W, 3): mirror W
    labels = None if batch.labels is None else batch.labels.copy()
    if labels is not None:
        labels[flipped] = labels[flipped][:, :, :, ::-1]  # (B, T, H, W)
    probs[flipped] = probs[flipped][..., FLIP_ACTIONS]
    actions[flipped] = FLIP_ACTIONS[actions[flipped]]
    student_actions[flipped] = FLIP_ACTIONS[student_actions[flipped]]
    mid_episode = flipped & (starts[:, 0] == 0.0)
    if burn_in > 0:
        mask[mid_episode, :burn_in] = False
    starts[flipped, 0] = 1.0
    h[flipped] = 0.0
    c[flipped] = 0.0
    return replace(
        batch,
        images=images,
        teacher_probs=probs,
        actions=actions,
        student_actions=student_actions,
        episode_starts=starts,
        mask=mask,
        states=(h, c),
        labels=labels,
    )


def kl_teacher_student(teacher_probs: th.Tensor, student_log_probs: th.Tensor, mask: th.Tensor) -> th.Tensor:
    """Mean over ``mask`` of ``KL(teacher || student)``; ``0 log 0 = 0``.

    Args:
        teacher_probs: ``(N, A)`` probabilities.
        student_log_probs: ``(N, A)`` log-probabilities (normalised).
        mask: ``(N,)`` bool or 0/1, the steps that count.
    """
    kl = (th.xlogy(teacher_probs, teacher_probs) - teacher_probs * student_log_probs).sum(dim=-1)
    weights = mask.to(kl.dtype)
    return (kl * weights).sum() / weights.sum().clamp_min(1.0)


class DaggerLearner:
    """Trains the student on buffer windows (see the module docstring).

    Args:
        student: the student policy; its SB3 Adam optimizer is used (lr set by the caller).
        flip_prob: probability that a window is flipped left-right.
        flip_burn_in: see :func:`flip_windows`.
        max_grad_norm: clip the gradient norm (0: no clipping; with a perception head, of the
            student's and the head's gradients together).
        perception: the dense perception loss (``None``: the KL alone, the paper's student).
        image_augment: transforms of the student's images (``None``: none but the flip).
    """

    def __init__(
        self,
        student: VisualTrackerPolicy,
        flip_prob: float = 0.5,
        flip_burn_in: int = 0,
        max_grad_norm: float = 0.0,
        perception: PerceptionLoss | None = None,
        image_augment: ImageAugment | None = None,
    ) -> None:
        if not 0.0 <= flip_prob <= 1.0:
            raise ValueError(f"flip_prob={flip_prob!r} invalid; valid: 0..1")
        if perception is not None and not student.attention:
            raise ValueError("a perception loss needs the student's ConvLSTM attention (attention=True)")
        self.perception = perception
        self.image_augment = image_augment if image_augment is not None and image_augment.active else None
        self.student = student
        self.flip_prob = flip_prob
        self.flip_burn_in = flip_burn_in
        self.max_grad_norm = max_grad_norm
        self.updates = 0

    def augment(self, batch: WindowBatch, rng: np.random.Generator) -> tuple[WindowBatch, int]:
        """Flip each window with probability ``flip_prob`` (drawn from ``rng``), then the image
        transforms if any; also returns how many windows were flipped."""
        flipped = rng.random(batch.batch_size) < self.flip_prob
        count = int(flipped.sum())
        if count:
            batch = flip_windows(batch, flipped, self.flip_burn_in)
        if self.image_augment is not None:
            batch = self.image_augment(batch, rng)
        return batch, count

    def log_probs(self, batch: WindowBatch) -> th.Tensor:
        """The student's log-probabilities ``(B * T, A)`` over the batch, one fused recurrent call."""
        device = self.student.device
        b_size, T = batch.mask.shape
        # uint8 on the device; SB3's preprocessing scales it to [0, 1] (sequence-major: b * T + t).
        images = th.as_tensor(batch.images.reshape(b_size * T, *batch.images.shape[2:]), device=device)
        h, c = (th.as_tensor(s, device=device).unsqueeze(0) for s in batch.states)
        starts = th.as_tensor(batch.episode_starts.reshape(-1), device=device)
        distribution, _ = self.student.get_distribution({"image": images}, (h, c), starts)
        return distribution.distribution.logits

    def loss(self, batch: WindowBatch) -> th.Tensor:
        """KL(teacher || student) over the valid steps of ``batch`` (no augmentation)."""
        device = self.student.device
        probs = th.as_tensor(batch.teacher_probs.reshape(-1, batch.teacher_probs.shape[-1]), device=device)
        mask = th.as_tensor(batch.mask.reshape(-1), device=device)
        return kl_teacher_student(probs, self.log_probs(batch), mask)

    def losses(self, batch: WindowBatch) -> tuple[th.Tensor, th.Tensor | None, dict[str, float]]:
        """The KL, the perception loss (``None`` without one) and the perception's figures, from
        one forward pass.

        Raises:
            ValueError: a perception loss and a batch without label maps.
        """
        if self.perception is None:
            return self.loss(batch), None, {}
        if batch.labels is None:
            raise ValueError("the perception loss needs label maps in the batch: collect with labels=True")
        with capture_attention_state(self.student.lstm_actor) as maps:
            kl = self.loss(batch)
        device = self.student.device
        perception, figures = self.perception.loss(
            th.cat(maps), th.as_tensor(batch.labels, device=device), th.as_tensor(batch.mask, device=device)
        )
        return kl, perception, figures

    def _parameters(self) -> list[th.nn.Parameter]:
        head = [] if self.perception is None else list(self.perception.head.parameters())
        return list(self.student.parameters()) + head

    def update(self, batch: WindowBatch, rng: np.random.Generator | None = None) -> dict[str, Any]:
        """One Adam step on ``batch`` (augmented with ``rng`` when given); returns its figures."""
        flipped = 0
        if rng is not None:
            batch, flipped = self.augment(batch, rng)
        self.student.set_training_mode(True)
        kl, perception, figures = self.losses(batch)
        loss = kl if perception is None else kl + self.perception.weight * perception  # type: ignore[union-attr]
        optimizers = [self.student.optimizer] + (
            [] if self.perception is None else [self.perception.optimizer]
        )
        for optimizer in optimizers:
            optimizer.zero_grad(set_to_none=True)
        loss.backward()
        parameters = self._parameters()
        if self.max_grad_norm > 0:
            grad_norm = float(th.nn.utils.clip_grad_norm_(parameters, self.max_grad_norm))
        else:
            grad_norm = float(th.norm(th.stack([p.grad.norm() for p in parameters if p.grad is not None])))
        for optimizer in optimizers:
            optimizer.step()
        self.updates += 1
        out = {
            "kl": float(kl.detach()),
            "grad_norm": grad_norm,
            "valid_steps": int(batch.mask.sum()),
            "flipped": flipped,
        }
        if perception is not None:
            out.update({"perception": float(perception.detach()), **figures})
        return out

    @th.no_grad()
    def refresh_states(self, buffer: EpisodeBuffer, episodes_per_call: int = 32) -> int:
        """Recompute every buffered episode's stored window-start states with the current student.

        Episodes go through in groups of ``episodes_per_call``, one fused call per window index
        (``episodes_per_call * window`` frames): state ``k + 1`` is the state after window ``k``
        started from state ``k`` (state 0 is the episode start, zeros). Returns the frames run.
        """
        if episodes_per_call < 1:
            raise ValueError(f"episodes_per_call={episodes_per_call!r} invalid; valid: a positive int")
        device = self.student.device
        T = buffer.window
        frames = 0
        # Longest first, so a group's episodes drop out of the window loop together.
        episodes = sorted((e for e in buffer.episodes if e.num_windows > 1), key=lambda e: -e.length)
        for lo in range(0, len(episodes), episodes_per_call):
            group = episodes[lo : lo + episodes_per_call]
            hidden = group[0].states.shape[2]
            h = th.zeros(1, len(group), hidden, device=device)
            c = th.zeros_like(h)
            for k in range(group[0].num_windows - 1):
                active = [i for i, e in enumerate(group) if e.num_windows > k + 1]  # window k is full
                images = np.concatenate([group[i].images(k * T, (k + 1) * T) for i in active])
                starts = th.zeros(len(active) * T, device=device)
                if k == 0:
                    starts[::T] = 1.0
                index = th.as_tensor(active, device=device)
                _, (h_new, c_new) = self.student.get_distribution(
                    {"image": th.as_tensor(images, device=device)}, (h[:, index], c[:, index]), starts
                )
                h[:, index], c[:, index] = h_new, c_new
                new = th.stack([h_new[0], c_new[0]], dim=1).cpu().numpy()  # (A, 2, hidden)
                for j, i in enumerate(active):
                    group[i].states[k + 1] = new[j]
                frames += len(images)
        return frames


def make_learner(student: VisualTrackerPolicy, config: LearnerConfig) -> DaggerLearner:
    """The learner of ``config`` (flip, clipping, perception loss and image transforms) for ``student``."""
    perception = None
    if config.perception_weight > 0:
        perception = PerceptionLoss(
            student.lstm_actor.conv_lstm_channels,
            config.perception_weight,
            config.perception_dice,
            learning_rate=config.learning_rate,
            adam_eps=config.adam_eps,
            device=student.device,
        )
    image_augment = ImageAugment(config.color_jitter, config.random_conv_prob, config.paste_prob)
    return DaggerLearner(
        student, config.flip_prob, config.flip_burn_in, config.max_grad_norm, perception, image_augment
    )
