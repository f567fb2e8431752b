"""The DAgger episode buffer: the last N teacher-labelled episodes, frames compressed, sampled as windows.

What one :class:`Episode` keeps, per step ``t`` of its ``L`` steps:

- the tracker's image, zlib-compressed one frame at a time (lossless, level 1 by default): the
  augmented room compresses 3x to 13x per episode, about 6x on average (``benchmarks/bench_distill.py``
  on 517 rendered frames: 7,047 bytes a frame), so with the stored states below 500 episodes of
  500 steps at 120 x 120 take about 2.1 GiB (1.6 GiB of frames) instead of 10.1 GiB raw;
- with ``labels``, the per-pixel class map of each frame (:mod:`sb3_avt.envs.labels`: background,
  static, target, distractor; ``uint8``), compressed like the frames: training data for the
  learner's perception loss and background pasting, never shown to a tracker;
- the teacher's action probabilities (7 float32), the executed action and the student's sampled
  action (int8), and the episode-start flag (only step 0 is set: samplers collect whole episodes);
- every ``window`` steps, the student's recurrent state ``(h, c)`` that went *into* step
  ``k * window`` (zeros at ``k = 0``), in float16: ``2 x 13056 x 2`` bytes, 52 KiB per stored state,
  about 1 MiB per 500-step episode at ``window=25``.

Windows: a training window is ``[k * window, min((k + 1) * window, L))`` for a ``k`` drawn uniformly
among the episode's ``ceil(L / window)`` windows, the episode itself drawn uniformly from the buffer
(both with the caller's ``np.random.Generator``). A window never crosses an episode end; the last
one of an episode is padded to ``window`` steps and its padding masked out.

Stored-state staleness: the state a window starts from is the one the student had *when the
episode was sampled*, computed by the parameters of that time, not by the learner's current ones
(R2D2's "stored state" strategy). It goes staler as the episode ages in the buffer; the learner
only uses it as the starting point of truncated BPTT, exactly as R2D2 does without burn-in.
"""

from __future__ import annotations

import sys
import zlib
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sb3_avt.envs.constants import NUM_ACTIONS


def compress_frame(frame: np.ndarray, level: int = 1) -> bytes:
    """Lossless zlib of a ``uint8`` frame (its bytes in C order)."""
    if frame.dtype != np.uint8:
        raise TypeError(f"frames must be uint8, got {frame.dtype}")
    return zlib.compress(np.ascontiguousarray(frame).tobytes(), level)


def decompress_frames(blobs: Iterable[bytes], shape: tuple[int, ...]) -> np.ndarray:
    """``(n, *shape)`` uint8 frames from their :func:`compress_frame` blobs."""
    data = [np.frombuffer(zlib.decompress(b), dtype=np.uint8) for b in blobs]
    return np.stack(data).reshape(len(data), *shape) if data else np.zeros((0, *shape), np.uint8)


@dataclass
class Episode:
    """One teacher-labelled episode as collected by a sampler (see the module docstring).

    Attributes:
        frames: one :func:`compress_frame` blob per step.
        frame_shape: ``(H, W, 3)``.
        teacher_probs: ``(L, 7)`` float32, the teacher's action probabilities.
        actions: ``(L,)`` int8, the executed actions.
        student_actions: ``(L,)`` int8, the student's sampled actions.
        episode_starts: ``(L,)`` bool, True at step 0.
        states: ``(ceil(L / window), 2, hidden)`` (float16 by default), ``(h, c)`` into step ``k * window``.
        window: the stride of ``states``.
        info: the episode's figures (``return``, ``length``, ``success``, ``beta``, sampler id, ...).
        labels: ``None``, or one :func:`compress_frame` blob per step of its ``(H, W)`` label map.
    """

    frames: list[bytes]
    frame_shape: tuple[int, int, int]
    teacher_probs: np.ndarray
    actions: np.ndarray
    student_actions: np.ndarray
    episode_starts: np.ndarray
    states: np.ndarray
    window: int
    info: dict[str, Any] = field(default_factory=dict)
    labels: list[bytes] | None = None
    _nbytes: int | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = len(self.frames)
        if n < 1:
            raise ValueError("an episode needs at least one step")
        per_step = (self.teacher_probs, self.actions, self.student_actions, self.episode_starts)
        if any(len(a) != n for a in per_step) or self.teacher_probs.shape[1:] != (NUM_ACTIONS,):
            raise ValueError(
                f"episode arrays disagree: {n} frames, teacher_probs {self.teacher_probs.shape}, actions "
                f"{self.actions.shape}, student_actions {self.student_actions.shape}, starts {self.episode_starts.shape}"
            )
        if self.labels is not None and len(self.labels) != n:
            raise ValueError(f"episode has {n} frames but {len(self.labels)} label maps")
        if self.window < 1 or self.states.shape[:2] != (-(-n // self.window), 2):
            raise ValueError(
                f"states {self.states.shape} do not fit {n} steps with window {self.window}: need "
                f"({-(-n // max(self.window, 1))}, 2, hidden)"
            )

    @property
    def length(self) -> int:
        return len(self.frames)

    @property
    def num_windows(self) -> int:
        return int(self.states.shape[0])

    def images(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Decompressed frames ``[start, stop)``, ``(n, H, W, 3)`` uint8."""
        return decompress_frames(self.frames[start:stop], self.frame_shape)

    def label_maps(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Decompressed label maps ``[start, stop)``, ``(n, H, W)`` uint8.

        Raises:
            ValueError: the episode was collected without labels.
        """
        if self.labels is None:
            raise ValueError("this episode has no label maps: collect it with labels=True")
        return decompress_frames(self.labels[start:stop], self.frame_shape[:2])

    def frame_bytes(self) -> int:
        """Compressed size of the frames (payload only)."""
        return sum(len(b) for b in self.frames)

    def nbytes(self) -> int:
        """Memory held by this episode: frame objects (with their headers), arrays, list slots."""
        if self._nbytes is None:  # an episode is not changed once collected: count once
            arrays = (
                self.teacher_probs,
                self.actions,
                self.student_actions,
                self.episode_starts,
                self.states,
            )
            blobs = self.frames + (self.labels or [])
            self._nbytes = (
                sum(sys.getsizeof(b) for b in blobs)
                + sys.getsizeof(self.frames)
                + (sys.getsizeof(self.labels) if self.labels is not None else 0)
                + sum(a.nbytes for a in arrays)
            )
        return self._nbytes


@dataclass
class WindowBatch:
    """``B`` windows of ``T`` steps, padded at episode ends (``mask`` False there).

    Attributes:
        images: ``(B, T, H, W, 3)`` uint8 (padding steps are black).
        teacher_probs: ``(B, T, 7)`` float32 (padding rows are uniform, never in the loss).
        actions, student_actions: ``(B, T)`` int64 (padding 0).
        mask: ``(B, T)`` bool, True on real steps.
        episode_starts: ``(B, T)`` float32, 1.0 where a step starts an episode (only ``t = 0``).
        states: ``(h, c)``, each ``(B, hidden)`` float32, the stored state into the window's first step.
        episode_index, window_index: ``(B,)`` which buffer episode (0 = oldest) and window each came from.
        labels: ``(B, T, H, W)`` uint8 label maps (padding: background) when every window's episode
            has them, else ``None``. Training data only.
    """

    images: np.ndarray
    teacher_probs: np.ndarray
    actions: np.ndarray
    student_actions: np.ndarray
    mask: np.ndarray
    episode_starts: np.ndarray
    states: tuple[np.ndarray, np.ndarray]
    episode_index: np.ndarray
    window_index: np.ndarray
    labels: np.ndarray | None = None

    @property
    def batch_size(self) -> int:
        return int(self.mask.shape[0])

    @property
    def window(self) -> int:
        return int(self.mask.shape[1])


class EpisodeBuffer:
    """The last ``capacity`` episodes (oldest dropped first), sampled as aligned windows.

    Args:
        capacity: episodes kept (the SPEC: 500).
        window: window length ``T``; every added episode must store states with this stride.
    """

    def __init__(self, capacity: int = 500, window: int = 25) -> None:
        if capacity < 1 or window < 1:
            raise ValueError(f"capacity={capacity!r} and window={window!r} must be positive ints")
        self.capacity = capacity
        self.window = window
        self.episodes: deque[Episode] = deque(maxlen=capacity)
        self.added_episodes = 0
        self.added_steps = 0

    def __len__(self) -> int:
        return len(self.episodes)

    @property
    def num_steps(self) -> int:
        """Steps held now."""
        return sum(e.length for e in self.episodes)

    def add(self, episode: Episode) -> None:
        """Keep ``episode``, dropping the oldest one when full."""
        if episode.window != self.window:
            raise ValueError(
                f"episode stores states every {episode.window} steps, the buffer's window is {self.window}"
            )
        if self.episodes and episode.states.shape[2:] != self.episodes[0].states.shape[2:]:
            raise ValueError(
                f"episode state size {episode.states.shape[2:]} differs from the buffer's "
                f"{self.episodes[0].states.shape[2:]}"
            )
        self.episodes.append(episode)
        self.added_episodes += 1
        self.added_steps += episode.length

    def memory_bytes(self) -> int:
        """Bytes held by the stored episodes (frames, labels, states)."""
        return sum(e.nbytes() for e in self.episodes)

    def sample(self, batch_size: int, rng: np.random.Generator) -> WindowBatch:
        """``batch_size`` windows: episodes uniform over the buffer, then window starts uniform in each.

        Raises:
            ValueError: the buffer is empty or ``batch_size`` is not positive.
            TypeError: ``rng`` is not a ``numpy.random.Generator``.
        """
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        if not self.episodes:
            raise ValueError("the buffer is empty: add episodes before sampling")
        if batch_size < 1:
            raise ValueError(f"batch_size={batch_size!r} invalid; valid: a positive int")
        episode_index = rng.integers(len(self.episodes), size=batch_size)
        window_index = np.array([rng.integers(self.episodes[i].num_windows) for i in episode_index])
        return self.windows(episode_index, window_index)

    def windows(self, episode_index: np.ndarray, window_index: np.ndarray) -> WindowBatch:
        """The given windows (``window_index[b]`` of episode ``episode_index[b]``), padded and masked."""
        b_size, T = len(episode_index), self.window
        first = self.episodes[int(episode_index[0])]
        hidden = first.states.shape[2]
        images = np.zeros((b_size, T, *first.frame_shape), dtype=np.uint8)
        probs = np.full((b_size, T, NUM_ACTIONS), 1.0 / NUM_ACTIONS, dtype=np.float32)
        actions = np.zeros((b_size, T), dtype=np.int64)
        student_actions = np.zeros((b_size, T), dtype=np.int64)
        mask = np.zeros((b_size, T), dtype=bool)
        starts = np.zeros((b_size, T), dtype=np.float32)
        h = np.zeros((b_size, hidden), dtype=np.float32)
        c = np.zeros((b_size, hidden), dtype=np.float32)
        with_labels = all(self.episodes[int(i)].labels is not None for i in episode_index)
        labels = np.zeros((b_size, T, *first.frame_shape[:2]), dtype=np.uint8) if with_labels else None
        for b, (i, k) in enumerate(zip(episode_index, window_index, strict=True)):
            episode = self.episodes[int(i)]
            if not 0 <= k < episode.num_windows:
                raise ValueError(f"window {k} out of range for an episode of {episode.num_windows} windows")
            lo = int(k) * T
            hi = min(lo + T, episode.length)
            n = hi - lo
            images[b, :n] = episode.images(lo, hi)
            if labels is not None:
                labels[b, :n] = episode.label_maps(lo, hi)
            probs[b, :n] = episode.teacher_probs[lo:hi]
            actions[b, :n] = episode.actions[lo:hi]
            student_actions[b, :n] = episode.student_actions[lo:hi]
            starts[b, :n] = episode.episode_starts[lo:hi]
            mask[b, :n] = True
            h[b], c[b] = episode.states[int(k), 0], episode.states[int(k), 1]
        return WindowBatch(
            images,
            probs,
            actions,
            student_actions,
            mask,
            starts,
            (h, c),
            np.asarray(episode_index),
            np.asarray(window_index),
            labels,
        )
