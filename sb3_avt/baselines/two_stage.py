"""Two-stage tracker: a passive tracker feeding a box controller (SPEC section 6).

Each episode the passive tracker (CSRT, KCF or MIL from ``opencv-contrib``, or the deep Siamese
NanoTrack, :mod:`sb3_avt.baselines.nanotrack`) is initialised on the
first frame with the target's true box, read from the renderer's segmentation mask
(:meth:`~sb3_avt.envs.tracking_env.TrackingParallelEnv.target_box`); from then on it sees only the
images and updates its box, and a controller turns each box into one of the 7 actions: the
paper's :class:`~sb3_avt.baselines.box_controller.BoxController` or the distance-following
:class:`~sb3_avt.baselines.follow_controller.FollowController`. The paper's two-stage rows use
DaSiamRPN, ATOM and DiMP; the OpenCV trackers are weight-free stand-ins, NanoTrack a deep one.

The tracker ``"oracle"`` is no passive tracker: every step it reads the target's true box from the
renderer's segmentation (``env.target_box()``, one extra render a step). With the same controller
it separates "the tracker lost the target" from "the controller could not follow" (ours only,
privileged, labelled as an oracle in every table).

OpenCV's MIL draws its training samples from the C library's ``rand()`` (not from OpenCV's own
generator: ``cv2.setRNGSeed`` does not change it), so an episode's boxes depended on every MIL
episode run before it in the process. Each episode now reseeds it (``srand``) from a hash of its
first frame and box; an episode is then a function of itself alone: evaluating it again, or
replaying it for a video (:func:`sb3_avt.measure.runner.replay_episode`), gives the same boxes
whatever ran before. (KCF and CSRT draw no random numbers.)

The first box reaches the actor through ``observe_reset(env)``, which
:func:`sb3_avt.measure.runner.evaluate` calls right after every ``env.reset`` (after
``reset(agents)``); outside the runner, call :meth:`TwoStageTracker.set_initial_box` yourself.

Example:
    >>> from sb3_avt.evaluation import evaluate
    >>> result = evaluate(TwoStageTracker("csrt"), "nav-0", n_episodes=2,
    ...                   env_kwargs={"observation": "image"}, progress=False)  # doctest: +SKIP
"""

from __future__ import annotations

import ctypes
import zlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from sb3_avt.baselines.box_controller import Box, BoxController
from sb3_avt.baselines.follow_controller import FollowController
from sb3_avt.baselines.nanotrack import make_nanotrack, resolve_weights_dir
from sb3_avt.envs.tracking_env import TRACKER

#: Passive trackers by name, and the OpenCV class of each (NanoTrack reads its weights from a folder).
PASSIVE_TRACKERS = {
    "csrt": "TrackerCSRT",
    "kcf": "TrackerKCF",
    "mil": "TrackerMIL",
    "nanotrack": "TrackerNano",
}
#: The privileged box source: the target's true box from the segmentation, every step.
ORACLE = "oracle"
#: Every box source a :class:`TwoStageTracker` can run.
TWO_STAGE_TRACKERS = (*PASSIVE_TRACKERS, ORACLE)
#: Trackers whose weights come from a folder (:mod:`sb3_avt.baselines.nanotrack`).
DEEP_TRACKERS = ("nanotrack",)
Controller = BoxController | FollowController
_UNSET = object()


def make_passive_tracker(
    name: str, params: Mapping[str, Any] | None = None, weights: str | Path | None = None
) -> Any:
    """A fresh passive tracker by name (``"csrt"``, ``"kcf"``, ``"mil"``, ``"nanotrack"``; case-insensitive).

    Args:
        name: the tracker.
        params: OpenCV parameters to change from their defaults, e.g. ``{"detect_thresh": 0.15}``
            for KCF (the fields of ``cv2.TrackerKCF_Params``); NanoTrack takes none.
        weights: NanoTrack's weights folder (``None``: ``$SB3_AVT_NANOTRACK``, else the shared folder).

    Raises:
        ValueError: an unknown name or parameter, or NanoTrack's weights missing.
    """
    key = name.lower() if isinstance(name, str) else name
    if key not in PASSIVE_TRACKERS:
        raise ValueError(f"unknown passive tracker {name!r}; valid: {sorted(PASSIVE_TRACKERS)}")
    if key == "nanotrack":
        if params:
            raise ValueError(f"nanotrack takes no OpenCV parameters, got {dict(params)}; valid: {{}}")
        return make_nanotrack(weights)
    cls = PASSIVE_TRACKERS[key]
    factory = getattr(cv2, f"{cls}_create", None) or getattr(cv2, cls).create
    if not params:
        return factory()
    options = (getattr(cv2, f"{cls}_Params", None) or getattr(cv2, cls).Params)()
    valid = sorted(k for k in dir(options) if not k.startswith("_"))
    for k, v in params.items():
        if k not in valid:
            raise ValueError(f"unknown {key} parameter {k!r}; valid: {valid}")
        setattr(options, k, v)
    return factory(options)


def _load_libc() -> Any:
    try:
        return ctypes.CDLL(None)  # the process's own C library (POSIX)
    except OSError:  # pragma: no cover - e.g. Windows, where MIL episodes stay unseeded
        return None


_LIBC = _load_libc()


def _seed_c_rand(seed: int) -> None:
    """``srand(seed)`` of the C library that OpenCV links (MIL's sample positions come from ``rand()``)."""
    if _LIBC is not None and hasattr(_LIBC, "srand"):
        _LIBC.srand(ctypes.c_uint(seed & 0xFFFFFFFF))


def _image_of(observation: Any) -> np.ndarray:
    image = observation.get("image") if isinstance(observation, Mapping) else observation
    if not isinstance(image, np.ndarray) or image.ndim != 3 or image.shape[2] != 3:
        raise TypeError(
            "TwoStageTracker reads the first-person image: use observation='image' or 'both' "
            f"(got {type(observation).__name__})"
        )
    return np.ascontiguousarray(image[:, :, ::-1])  # OpenCV's trackers expect BGR


def _valid(box: Sequence[float], width: int, height: int) -> bool:
    x, y, w, h = box
    return w >= 1 and h >= 1 and x < width and y < height and x + w > 0 and y + h > 0


class TwoStageTracker:
    """An :class:`~sb3_avt.common.actors.Actor` for the tracker role: passive tracker + box controller.

    Args:
        tracker: ``"csrt"``, ``"kcf"``, ``"mil"``, ``"nanotrack"`` or ``"oracle"`` (the true box).
        controller: the box controller (:class:`BoxController` or :class:`FollowController`); the
            defaults are untuned, load tuned gains with
            :func:`~sb3_avt.baselines.box_controller.load_gains` or
            :func:`~sb3_avt.baselines.follow_controller.load_follow_controller`.
        params: OpenCV parameters of the passive tracker to change from their defaults.
        weights: NanoTrack's weights folder (``None``: ``$SB3_AVT_NANOTRACK``, else the shared folder).

    Attributes:
        box: the tracker's box ``(x, y, w, h)`` in the last frame, ``None`` while it reports a
            failure or a confidence the controller counts as lost (the controller then turns toward
            where the box was last seen; the passive tracker keeps being updated and may find the
            target again).
        score: the passive tracker's confidence in its last box (NanoTrack's, in ``[0, 1]``);
            ``None`` for trackers that report none.
        lost_steps: steps of this episode without a box.

    Raises:
        ValueError: an unknown tracker name or parameter, or NanoTrack's weights missing.
    """

    def __init__(
        self,
        tracker: str = "csrt",
        controller: Controller | None = None,
        params: Mapping[str, Any] | None = None,
        weights: str | Path | None = None,
    ) -> None:
        name = tracker.lower() if isinstance(tracker, str) else tracker
        if name not in TWO_STAGE_TRACKERS:
            raise ValueError(f"unknown two-stage tracker {tracker!r}; valid: {list(TWO_STAGE_TRACKERS)}")
        self.weights = resolve_weights_dir(weights) if name in DEEP_TRACKERS else None
        if name != ORACLE:
            make_passive_tracker(name, params, self.weights)  # fail on a bad parameter now
        self.name = name
        self.params = dict(params or {})
        self.controller: Controller = controller or BoxController()
        self._initial: Any = _UNSET
        self._passive: Any = None
        self._env: Any = None
        self._started = False
        self.box: Box | None = None
        self.score: float | None = None
        self.lost_steps = 0
        self._last_x_err = 0.0

    def reset(self, agents: Sequence[str] = (TRACKER,)) -> None:
        """Start an episode: the next :meth:`act` initialises a fresh passive tracker."""
        if len(agents) > 1:
            raise ValueError(f"TwoStageTracker drives one agent, got {list(agents)}")
        self._passive = None
        self._started = False
        self.box = None
        self.score = None
        self.lost_steps = 0
        self._last_x_err = 0.0

    def observe_reset(self, env: Any) -> None:
        """Read the target's true box in the first frame from the env (``env.target_box()``).

        The oracle keeps ``env`` and reads the true box from it every step.
        """
        self._env = env
        self.set_initial_box(env.target_box())

    def set_initial_box(self, box: Box | None) -> None:
        """The target's box ``(x, y, w, h)`` in the next episode's first frame (``None``: not in view)."""
        self._initial = None if box is None else tuple(float(v) for v in box)

    def act(self, observations: Mapping[str, Any]) -> dict[str, int]:
        """One action for the tracker from its image (``observations`` holds one agent)."""
        if len(observations) != 1:
            raise ValueError(f"TwoStageTracker drives one agent, got {list(observations)}")
        ((agent, observation),) = observations.items()
        image = _image_of(observation)
        height, width = image.shape[:2]
        if not self._started:
            self._start(image)
        elif self.name == ORACLE:
            box = self._env.target_box()
            self.box = None if box is None else tuple(float(v) for v in box)
        elif self._passive is not None:
            ok, box = self._passive.update(image)
            score = getattr(self._passive, "getTrackingScore", None)
            self.score = None if score is None else float(score())
            found = ok and _valid(box, width, height) and not self.controller.is_lost(self.score)
            self.box = tuple(float(v) for v in box) if found else None
        if self.box is None:
            self.lost_steps += 1
        else:
            self._last_x_err = self.controller.errors(self.box, (width, height))[1]
        return {agent: self.controller.action(self.box, (width, height), self._last_x_err)}

    def _start(self, image: np.ndarray) -> None:
        if self._initial is _UNSET:
            raise RuntimeError(
                "TwoStageTracker has no first box: call observe_reset(env) (the evaluation runner does) "
                "or set_initial_box(box) after each env.reset(), before act()"
            )
        if self.name == ORACLE and self._env is None:
            raise RuntimeError(
                "the oracle reads the env's true box every step: call observe_reset(env) first"
            )
        box, self._initial = self._initial, _UNSET
        self._started = True
        if box is None:
            self.box = None  # target not in the first frame: nothing to track, search all episode
            return
        self.box = box
        if self.name == ORACLE:
            return
        first = tuple(int(round(v)) for v in box)
        _seed_c_rand(zlib.crc32(image.tobytes() + repr(first).encode()))  # for MIL: see the module doc
        self._passive = make_passive_tracker(self.name, self.params, self.weights)
        self._passive.init(image, first)


class TwoStageTrackers:
    """One :class:`TwoStageTracker` per agent, for games run side by side.

    :class:`~sb3_avt.selfplay.vec_env.SelfPlayVecEnv` (and so the batched evaluator and the
    adversarial test) hands every agent of a freshly reset game to ``reset`` and then to
    :meth:`observe_game_reset` with the game, whose ``target_box()`` gives the first box, as the
    sequential runner's ``observe_reset(env)`` does for one tracker.

    Args:
        args, kwargs: those of :class:`TwoStageTracker` (``tracker``, ``controller``, ``params``, ``weights``);
            the controller is shared, it holds only gains.

    Attributes:
        prototype: a tracker of those arguments; each agent's is a fresh copy of it.
        trackers: each agent's tracker.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.prototype = TwoStageTracker(*args, **kwargs)  # checks the name and parameters now
        self.trackers: dict[str, TwoStageTracker] = {}

    def reset(self, agents: Sequence[str]) -> None:
        """A fresh passive tracker for each of ``agents`` (it waits for its first box)."""
        p = self.prototype
        for a in agents:
            self.trackers[a] = TwoStageTracker(p.name, p.controller, p.params, p.weights)

    def observe_game_reset(self, agents: Sequence[str], game: Any) -> None:
        """The target's true box in the first frame of ``game`` (``game.target_box()``) for ``agents``."""
        for a in agents:
            self.trackers[a].observe_reset(game)

    def forget(self, agents: Sequence[str]) -> None:
        for a in agents:
            self.trackers.pop(a, None)

    def act(self, observations: Mapping[str, Any]) -> dict[str, int]:
        """Each agent's action from its own passive tracker and image."""
        out: dict[str, int] = {}
        for agent, observation in observations.items():
            if agent not in self.trackers:
                raise RuntimeError(f"agent {agent!r} acts before reset([{agent!r}]) and observe_game_reset")
            out.update(self.trackers[agent].act({agent: observation}))
        return out


__all__ = [
    "DEEP_TRACKERS",
    "ORACLE",
    "PASSIVE_TRACKERS",
    "TWO_STAGE_TRACKERS",
    "TwoStageTracker",
    "TwoStageTrackers",
    "make_passive_tracker",
]
