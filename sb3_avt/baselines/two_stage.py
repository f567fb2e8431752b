"""Two-stage tracker: a passive OpenCV tracker feeding the bounding-box controller (SPEC section 6).

Each episode the passive tracker (CSRT, KCF or MIL from ``opencv-contrib``) is initialised on the
first frame with the target's true box, read from the renderer's segmentation mask
(:meth:`~sb3_avt.envs.tracking_env.TrackingParallelEnv.target_box`); from then on it sees only the
images and updates its box, and :class:`~sb3_avt.baselines.box_controller.BoxController` turns
each box into one of the 7 actions. The paper's two-stage rows use DaSiamRPN, ATOM and DiMP; these
OpenCV trackers are the weight-free stand-ins.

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
from typing import Any

import cv2
import numpy as np

from sb3_avt.baselines.box_controller import Box, BoxController
from sb3_avt.envs.tracking_env import TRACKER

#: Passive trackers by name, and the OpenCV factory of each.
PASSIVE_TRACKERS = {"csrt": "TrackerCSRT", "kcf": "TrackerKCF", "mil": "TrackerMIL"}
_UNSET = object()


def make_passive_tracker(name: str, params: Mapping[str, Any] | None = None) -> Any:
    """A fresh OpenCV tracker by name (``"csrt"``, ``"kcf"``, ``"mil"``; case-insensitive).

    Args:
        name: the tracker.
        params: OpenCV parameters to change from their defaults, e.g. ``{"detect_thresh": 0.15}``
            for KCF (the fields of ``cv2.TrackerKCF_Params``).

    Raises:
        ValueError: an unknown name or parameter.
    """
    key = name.lower() if isinstance(name, str) else name
    if key not in PASSIVE_TRACKERS:
        raise ValueError(f"unknown passive tracker {name!r}; valid: {sorted(PASSIVE_TRACKERS)}")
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
        tracker: ``"csrt"``, ``"kcf"`` or ``"mil"``.
        controller: the box controller; the defaults are untuned, load tuned gains with
            :func:`~sb3_avt.baselines.box_controller.load_gains`.
        params: OpenCV parameters of the passive tracker to change from their defaults.

    Attributes:
        box: the passive tracker's box ``(x, y, w, h)`` in the last frame, ``None`` while it reports
            a failure (the controller then turns toward where the box was last seen; the passive
            tracker keeps being updated and may find the target again).
        lost_steps: steps of this episode without a box.

    Raises:
        ValueError: an unknown tracker name or parameter.
    """

    def __init__(
        self,
        tracker: str = "csrt",
        controller: BoxController | None = None,
        params: Mapping[str, Any] | None = None,
    ) -> None:
        make_passive_tracker(tracker, params)  # fail on a bad name now, not at the first episode
        self.name = tracker.lower()
        self.params = dict(params or {})
        self.controller = controller or BoxController()
        self._initial: Any = _UNSET
        self._passive: Any = None
        self._started = False
        self.box: Box | None = None
        self.lost_steps = 0
        self._last_x_err = 0.0

    def reset(self, agents: Sequence[str] = (TRACKER,)) -> None:
        """Start an episode: the next :meth:`act` initialises a fresh passive tracker."""
        if len(agents) > 1:
            raise ValueError(f"TwoStageTracker drives one agent, got {list(agents)}")
        self._passive = None
        self._started = False
        self.box = None
        self.lost_steps = 0
        self._last_x_err = 0.0

    def observe_reset(self, env: Any) -> None:
        """Read the target's true box in the first frame from the env (``env.target_box()``)."""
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
        elif self._passive is not None:
            ok, box = self._passive.update(image)
            self.box = tuple(float(v) for v in box) if ok and _valid(box, width, height) else None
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
        box, self._initial = self._initial, _UNSET
        self._started = True
        if box is None:
            self.box = None  # target not in the first frame: nothing to track, search all episode
            return
        first = tuple(int(round(v)) for v in box)
        _seed_c_rand(zlib.crc32(image.tobytes() + repr(first).encode()))  # for MIL: see the module doc
        self._passive = make_passive_tracker(self.name, self.params)
        self._passive.init(image, first)
        self.box = box


class TwoStageTrackers:
    """One :class:`TwoStageTracker` per agent, for games run side by side.

    :class:`~sb3_avt.selfplay.vec_env.SelfPlayVecEnv` (and so the batched evaluator and the
    adversarial test) hands every agent of a freshly reset game to ``reset`` and then to
    :meth:`observe_game_reset` with the game, whose ``target_box()`` gives the first box, as the
    sequential runner's ``observe_reset(env)`` does for one tracker.

    Args:
        args, kwargs: those of :class:`TwoStageTracker` (``tracker``, ``controller``, ``params``);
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
            self.trackers[a] = TwoStageTracker(p.name, p.controller, p.params)

    def observe_game_reset(self, agents: Sequence[str], game: Any) -> None:
        """The target's true box in the first frame of ``game`` (``game.target_box()``) for ``agents``."""
        box = game.target_box()
        for a in agents:
            self.trackers[a].set_initial_box(box)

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


__all__ = ["PASSIVE_TRACKERS", "TwoStageTracker", "TwoStageTrackers", "make_passive_tracker"]
