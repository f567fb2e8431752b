"""Does a visual tracker fail at seeing or at steering? Its maps beside the true target, per step.

Issue 38, item 6. :func:`record_seeing` replays held-out episodes of a student (the episodes of
:func:`~sb3_avt.measure.runner.evaluate` with the same seeds, via
:func:`~sb3_avt.measure.runner.replay_episode`) and keeps, for every step, the frame it saw, the
true class map of that frame (:meth:`~sb3_avt.envs.tracking_env.TrackingParallelEnv.tracker_labels`,
drawn here for the reader: the tracker is handed its observation only, exactly as in evaluation),
the student's recurrent attention (the mean over channels of its ConvLSTM gate, one cell per CNN map
cell) and, when the run's perception head is given, the head's target map read from the same
ConvLSTM state.

Per step it scores whether the map's peak cell holds target pixels (:func:`peak_on`); per episode,
the share of in-view steps with the peak on the target. :func:`verdict` calls a failed episode a
failure of **seeing** when that share is under one half (the map was elsewhere while the target was
in view) and of **steering** otherwise (it looked at the target and still lost it). The rule is
crude on purpose: a reader checks it against the pictures of
:mod:`sb3_avt.reporting.seeing_figure`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from torch.nn import functional

from sb3_avt.common.actors import SB3Actor
from sb3_avt.distill.perception import PerceptionHead, capture_attention_state
from sb3_avt.envs.labels import DISTRACTOR, TARGET
from sb3_avt.measure.metrics import EpisodeRecord
from sb3_avt.measure.runner import replay_episode

#: Share of in-view steps with the map's peak on the target below which a failure is "seeing".
SEEING_BAR = 0.5


def load_perception_head(path: str | Path, channels: int) -> PerceptionHead:
    """The perception head a perception run saved (``run_dir/perception_head.pt``), read as tensors only.

    Raises:
        ValueError: no such file, or not a head for ``channels`` ConvLSTM channels.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(
            f"perception head {path.as_posix()!r}: no such file (a perception run writes run_dir/perception_head.pt)"
        )
    state = th.load(path, map_location="cpu", weights_only=True)
    head = PerceptionHead(channels)
    try:
        head.load_state_dict(state["head"])
    except (KeyError, TypeError, RuntimeError) as e:
        raise ValueError(
            f"perception head {path.as_posix()!r} does not fit a {channels}-channel ConvLSTM: {e}"
        ) from e
    return head.eval()


def peak_on(score: np.ndarray, labels: np.ndarray, cls: int) -> bool:
    """Whether the highest cell of ``score`` ``(S, S)`` holds pixels of class ``cls`` in ``labels`` ``(H, W)``."""
    side = score.shape[-1]
    share = functional.adaptive_avg_pool2d(th.from_numpy((labels == cls).astype(np.float32))[None], side)[0]
    row, col = np.unravel_index(int(np.argmax(score)), score.shape)
    return bool(share[row, col] > 0)


@dataclass
class SeenEpisode:
    """One replayed episode, step by step (``T`` steps; frame ``t`` is what action ``t`` was chosen on).

    Attributes:
        scene, setting, seed: the episode.
        record: its record (length, failure kind: ``None`` for a success).
        frames: ``(T, H, W, 3)`` uint8, the tracker's views.
        labels: ``(T, H, W)`` uint8 class maps (:mod:`sb3_avt.envs.labels`).
        attention: ``(T, S, S)`` the mean ConvLSTM attention gate.
        target_map: ``(T, S, S)`` the perception head's target probability, or ``None``.
        in_view: ``(T,)`` bool, target pixels in the frame.
        peak_on_target, peak_on_distractor: ``(T,)`` bool, of the map a verdict reads (the head's
            target map when given, else the attention).
    """

    scene: str
    setting: str
    seed: int
    record: EpisodeRecord
    frames: np.ndarray
    labels: np.ndarray
    attention: np.ndarray
    target_map: np.ndarray | None
    in_view: np.ndarray = field(init=False)
    peak_on_target: np.ndarray = field(init=False)
    peak_on_distractor: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        maps = self.map
        self.in_view = np.array([(lab == TARGET).any() for lab in self.labels], bool)
        self.peak_on_target = np.array(
            [peak_on(m, lab, TARGET) for m, lab in zip(maps, self.labels, strict=True)]
        )
        self.peak_on_distractor = np.array(
            [peak_on(m, lab, DISTRACTOR) for m, lab in zip(maps, self.labels, strict=True)]
        )

    @property
    def map(self) -> np.ndarray:
        """The map the scores read: the head's target map if any, else the attention."""
        return self.attention if self.target_map is None else self.target_map

    @property
    def seeing_share(self) -> float:
        """Share of the steps with the target in view whose map peaks on it (nan: never in view)."""
        n = int(self.in_view.sum())
        return float(self.peak_on_target[self.in_view].mean()) if n else float("nan")

    def summary(self) -> dict[str, Any]:
        return {
            "scene": self.scene,
            "setting": self.setting,
            "seed": self.seed,
            "length": self.record.length,
            "failure": self.record.failure,
            "in_view": float(self.in_view.mean()),
            "seeing_share": self.seeing_share,
            "peak_on_distractor": float(self.peak_on_distractor[self.in_view].mean())
            if self.in_view.any()
            else float("nan"),
            "verdict": verdict(self),
        }


def verdict(episode: SeenEpisode) -> str:
    """``"success"``, or for a failure ``"seeing"`` / ``"steering"`` (see the module docstring)."""
    if episode.record.failure is None:
        return "success"
    share = episode.seeing_share
    return "seeing" if not share >= SEEING_BAR else "steering"


class _Recorder:
    """``on_step`` of :func:`replay_episode`: the view and labels after the reset and every step,
    and the maps of every forward pass of the student's core in between."""

    def __init__(self, core: Any, head: PerceptionHead | None) -> None:
        self.core, self.head = core, head
        self.frames: list[np.ndarray] = []
        self.labels: list[np.ndarray] = []
        self.attention: list[np.ndarray] = []
        self.target_map: list[np.ndarray] = []
        self.hidden: list[th.Tensor] = []

    def maps_of_last_action(self) -> None:
        if not self.hidden:
            return
        hidden = self.hidden[0][-1:]  # one game: the step's single row
        self.hidden.clear()
        with th.no_grad():
            gate = functional.hardsigmoid(self.core.attention_conv(hidden))[0].mean(dim=0)
            self.attention.append(gate.numpy().copy())
            if self.head is not None:
                self.target_map.append(th.sigmoid(self.head(hidden))[0, 0].numpy().copy())

    def __call__(self, env: Any) -> None:
        self.maps_of_last_action()
        self.frames.append(np.array(env.tracker_view(), copy=True))
        self.labels.append(env.tracker_labels())


def record_seeing(
    policy: Any,
    scene: str,
    setting: str,
    seeds: Sequence[int],
    env_kwargs: Mapping[str, Any],
    head: PerceptionHead | None = None,
    opponents: Any = None,
) -> list[SeenEpisode]:
    """Replay the episodes ``seeds`` of ``setting`` in ``scene`` with the student ``policy`` (sampled
    actions, as evaluated) and return what it saw and attended to at every step.

    Raises:
        ValueError: a student without the recurrent attention (nothing to draw).
    """
    core = policy.lstm_actor
    episodes = []
    for seed in seeds:
        recorder = _Recorder(core, head)
        with capture_attention_state(core) as hidden:
            recorder.hidden = hidden
            record = replay_episode(
                SB3Actor(policy), setting, int(seed), recorder, opponents, {**env_kwargs, "scene": scene}
            )
        steps = len(recorder.attention)  # the last view is after the last action: dropped
        episodes.append(
            SeenEpisode(
                scene,
                setting,
                int(seed),
                record,
                np.stack(recorder.frames[:steps]),
                np.stack(recorder.labels[:steps]),
                np.stack(recorder.attention),
                np.stack(recorder.target_map) if head is not None else None,
            )
        )
    return episodes
