"""Observation spaces and the grounded state.

Grounded state of agent ``i`` (a ``gymnasium.spaces.Dict``, fixed shape so SB3 can batch it):

- ``poses``: ``(MAX_AGENTS, 5)`` float32, row ``j`` the pose of agent ``j`` in agent ``i``'s frame,
  ``(rho / 2.5, cos theta, sin theta, cos phi, sin phi)`` (bounds: :func:`pose_bounds`), rows in the fixed order tracker, target,
  distractor_0..3. The row of ``i`` itself is ``(0, 1, 0, 1, 0)``; rows of absent distractors are 0.
  The order is how a policy knows which entry is the target (row 1) and which is itself.
- ``mask``: ``(MAX_AGENTS,)`` float32, 1 for agents present this episode (always a prefix).
- ``ranges`` (the tracker's only, with ``EnvConfig.range_readings`` ``R > 0``): ``(R,)`` float32 in
  ``0..1``, how near walls and obstacles are around it, ``1 - distance / RANGE_MAX`` (0: nothing within
  ``RANGE_MAX``; the first ray straight ahead, then counter-clockwise; :meth:`sb3_avt.envs.world.World.ranges`).
- ``motion`` (the tracker's only, with ``EnvConfig.tracker_motion``): ``(3,)`` float32, the tracker's
  own smoothed velocity after its last action, ``(v / 2 m/s, w / 45 deg/s)``, and ``1`` if its last
  move was blocked by a contact (else ``0``); what it would feel of its own body (issue 14).
- ``occupancy`` (the tracker's only, with ``EnvConfig.occupancy_grid`` ``N > 0``): ``(N, N)`` float32
  in ``0..1``, how much of each cell of a ``OCCUPANCY_SIDE`` (6) m square centred on the tracker, in
  its frame, walls and obstacles cover (row index ahead, from behind it to in front; column index
  leftward, from its right to its left; :func:`sb3_avt.envs.occupancy.egocentric_grid`; issue 39).
- ``target_memory`` (the tracker's only, with ``EnvConfig.target_memory``): ``(4,)`` float32, where
  the tracker last saw the target, in its current frame ``(rho / 2.5, cos theta, sin theta)``, and
  the steps since then over ``LOST_STEPS`` (0 while it sees it, 1 when the episode ends lost).
- ``tracker_action``: ``(7,)`` float32 one-hot of the tracker's action, 0 for the tracker itself.
  The env fills in the tracker's last executed action; a caller that lets the tracker act first
  (self-play, SPEC section 4) overwrites it with :func:`with_tracker_action`.

The tracker's image is ``Box(0, 255, (S, S, 3), uint8)``; ``observation="both"`` gives the state keys
plus ``image``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from sb3_avt.envs.config import OBSERVATIONS
from sb3_avt.envs.constants import (
    LOST_STEPS,
    MAX_AGENTS,
    MAX_RHO_OBS,
    MOTION_BOUND,
    MOTION_FEATURES,
    MOTION_SCALE,
    NUM_ACTIONS,
    POSE_FEATURES,
    RHO_OBS_SCALE,
    TARGET_MEMORY_FEATURES,
)
from sb3_avt.envs.dynamics import wrap_angle


def pose_bounds() -> tuple[float, float]:
    """``(low, high)`` of every ``poses`` feature: ``-MAX_RHO_OBS..MAX_RHO_OBS``. The distance
    feature ``rho / 2.5`` lies in ``0..MAX_RHO_OBS`` and the cosines and sines in ``-1..1``; one
    finite bound for all keeps the space's repr a plain ``Box(-20.0, 20.0, (6, 5), float32)``, which
    the untrusted-file reader can parse (:mod:`sb3_avt.pool.untrusted`; a Box with per-element
    bounds is described by its arrays, which it cannot). Pools saved before these bounds
    (``-inf..inf``) still load: a checkpoint's Box that contains the env's is compatible
    (:func:`sb3_avt.pool.zoo_format.space_compatible`)."""
    return -MAX_RHO_OBS, MAX_RHO_OBS


def game_spaces() -> dict[str, tuple[spaces.Space | None, spaces.Space]]:
    """Per role, the observation space (``None``: it varies, e.g. a tracker's) and the action space
    every snapshot that plays the game must have: what a stage checks a pool against
    (:meth:`~sb3_avt.pool.zoo.Zoo.verify`) before a game draws a snapshot that cannot act in it."""
    act = spaces.Discrete(NUM_ACTIONS)
    return {"tracker": (None, act), "target": (state_space(), act), "distractor": (state_space(), act)}


def state_space(
    range_readings: int = 0, motion: bool = False, occupancy_grid: int = 0, target_memory: bool = False
) -> spaces.Dict:
    """The grounded-state observation space: every role's, and with any reading the tracker's, which
    then also holds ``ranges`` (``range_readings > 0``), ``motion``, ``occupancy``
    (``occupancy_grid > 0`` cells a side) and ``target_memory``; only the keys asked for."""
    low, high = pose_bounds()
    keys = {
        "poses": spaces.Box(low, high, shape=(MAX_AGENTS, POSE_FEATURES), dtype=np.float32),
        "mask": spaces.Box(0.0, 1.0, shape=(MAX_AGENTS,), dtype=np.float32),
        "tracker_action": spaces.Box(0.0, 1.0, shape=(NUM_ACTIONS,), dtype=np.float32),
    }
    if range_readings:
        keys["ranges"] = spaces.Box(0.0, 1.0, shape=(range_readings,), dtype=np.float32)
    if motion:
        keys["motion"] = spaces.Box(-MOTION_BOUND, MOTION_BOUND, shape=(MOTION_FEATURES,), dtype=np.float32)
    if occupancy_grid:
        keys["occupancy"] = spaces.Box(0.0, 1.0, shape=(occupancy_grid, occupancy_grid), dtype=np.float32)
    if target_memory:
        keys["target_memory"] = spaces.Box(low, high, shape=(TARGET_MEMORY_FEATURES,), dtype=np.float32)
    return spaces.Dict(keys)


def occupancy_grid_of(space: spaces.Space) -> int:
    """The cells a side of the ``occupancy`` grid an observation space holds (``0``: none)."""
    if isinstance(space, spaces.Dict) and "occupancy" in space.spaces:
        return int(space["occupancy"].shape[0])
    return 0


def target_memory_of(space: spaces.Space) -> bool:
    """Whether an observation space holds the tracker's ``target_memory``."""
    return isinstance(space, spaces.Dict) and "target_memory" in space.spaces


def memory_readings(pose: np.ndarray, last_seen: np.ndarray, unseen_steps: int) -> np.ndarray:
    """The ``target_memory`` key: ``last_seen`` (world ``x, y``) in the frame of a tracker at
    ``pose`` (``x, y, yaw``) as ``(rho / 2.5, cos theta, sin theta)``, and ``unseen_steps`` over
    ``LOST_STEPS`` (clipped to 1)."""
    dx, dy = float(last_seen[0] - pose[0]), float(last_seen[1] - pose[1])
    rho = float(np.hypot(dx, dy))
    theta = float(wrap_angle(np.arctan2(dy, dx) - pose[2])) if rho > 0.0 else 0.0
    return np.array(
        [
            min(rho * RHO_OBS_SCALE, MAX_RHO_OBS),
            np.cos(theta),
            np.sin(theta),
            min(unseen_steps / LOST_STEPS, 1.0),
        ],
        dtype=np.float32,
    )


def range_readings_of(space: spaces.Space) -> int:
    """How many range readings an observation space holds (``0``: none, or not a ``Dict``)."""
    if isinstance(space, spaces.Dict) and "ranges" in space.spaces:
        return int(space["ranges"].shape[0])
    return 0


def motion_of(space: spaces.Space) -> bool:
    """Whether an observation space holds the tracker's ``motion`` readings."""
    return isinstance(space, spaces.Dict) and "motion" in space.spaces


def motion_readings(velocity: np.ndarray, blocked: bool) -> np.ndarray:
    """The ``motion`` key from the tracker's smoothed ``(v m/s, w rad/s)`` and its blocked flag."""
    return np.array(
        [velocity[0] / MOTION_SCALE[0], velocity[1] / MOTION_SCALE[1], float(blocked)], dtype=np.float32
    )


#: The ``EnvConfig`` arguments that add keys to the tracker's grounded state.
STATE_READINGS = ("range_readings", "tracker_motion", "occupancy_grid", "target_memory")


@dataclass(frozen=True)
class TrackerView:
    """What a tracker reads of a game, as the env's arguments: ``observation`` (one of
    ``EnvConfig``'s ``OBSERVATIONS``), the image side ``image_size``, how many
    ``range_readings`` its state holds and whether it holds its ``motion``. One value travels from a loaded policy (:meth:`of`) to
    every game it plays (:meth:`env_kwargs`), so an entry point that adds a reading changes one
    place.

    Raises:
        ValueError: an unknown observation, or a negative number of range readings or cells.
    """

    observation: str = "state"
    image_size: int = 120
    range_readings: int = 0
    motion: bool = False
    occupancy_grid: int = 0
    target_memory: bool = False

    def __post_init__(self) -> None:
        if self.observation not in OBSERVATIONS:
            raise ValueError(f"unknown observation {self.observation!r}; valid: {list(OBSERVATIONS)}")
        if self.range_readings < 0:
            raise ValueError(f"range_readings={self.range_readings!r} invalid; valid: an int >= 0")
        if self.occupancy_grid < 0:
            raise ValueError(f"occupancy_grid={self.occupancy_grid!r} invalid; valid: an int >= 0")

    @classmethod
    def of(cls, space: spaces.Space) -> TrackerView:
        """The view a policy observing ``space`` needs: the state (with its ``ranges``, if any),
        an image (channels last, as the env gives it, or first, as SB3 stores a CNN's), or both.

        Raises:
            ValueError: a space that is neither the grounded state, an image, nor both.
        """
        if isinstance(space, spaces.Dict):
            extra = (
                range_readings_of(space),
                motion_of(space),
                occupancy_grid_of(space),
                target_memory_of(space),
            )
            if "image" not in space.spaces:
                return cls("state", 120, *extra)
            return cls("both", _image_side(space["image"]), *extra)
        if isinstance(space, spaces.Box) and len(space.shape) == 3:
            return cls("image", _image_side(space))
        raise ValueError(
            f"a model observing {space} cannot track here; valid: the grounded state, an image, or both"
        )

    def env_kwargs(self) -> dict[str, Any]:
        """``EnvConfig`` keyword arguments (``observation``, ``image_size``, ``range_readings`` and,
        when set, ``tracker_motion``: absent otherwise, so that callers' env kwargs stay as before)."""
        kwargs: dict[str, Any] = {
            "observation": self.observation,
            "image_size": self.image_size,
            "range_readings": self.range_readings,
        }
        if self.motion:
            kwargs["tracker_motion"] = True
        if self.occupancy_grid:
            kwargs["occupancy_grid"] = self.occupancy_grid
        if self.target_memory:
            kwargs["target_memory"] = True
        return kwargs

    def readings(self) -> dict[str, Any]:
        """The extra readings of the tracker's state as ``EnvConfig`` arguments, only those it has
        (``range_readings``, ``tracker_motion``, ``occupancy_grid``, ``target_memory``), for results
        files that record them when present."""
        kwargs = self.env_kwargs()
        return {k: kwargs[k] for k in STATE_READINGS if kwargs.get(k)}

    def all_readings(self) -> dict[str, Any]:
        """Every extra reading as ``EnvConfig`` arguments, those it lacks off: for replacing a
        game's with what this tracker reads (``dataclasses.replace(env_config, **view.all_readings())``)."""
        return {
            "range_readings": self.range_readings,
            "tracker_motion": self.motion,
            "occupancy_grid": self.occupancy_grid,
            "target_memory": self.target_memory,
        }

    def state_space(self) -> spaces.Dict:
        """The grounded-state space of a tracker with this view's readings."""
        return state_space(self.range_readings, self.motion, self.occupancy_grid, self.target_memory)


def _image_side(space: spaces.Space) -> int:
    """The side of a square image space, channels last (the env's) or first (SB3 transposes image
    observations for its CNNs, so a model trained on the camera stores ``(3, S, S)``; like SB3's
    ``is_image_space_channels_first``, the smallest axis is the channels')."""
    shape = space.shape
    return int(shape[1] if shape[0] < shape[-1] else shape[0])


def image_space(size: int) -> spaces.Box:
    """The first-person RGB image space."""
    return spaces.Box(0, 255, shape=(size, size, 3), dtype=np.uint8)


def both_space(
    size: int,
    range_readings: int = 0,
    motion: bool = False,
    occupancy_grid: int = 0,
    target_memory: bool = False,
) -> spaces.Dict:
    """Grounded state plus the image, for the teacher-student stage."""
    state = state_space(range_readings, motion, occupancy_grid, target_memory)
    return spaces.Dict({**state.spaces, "image": image_space(size)})


def pairwise_poses(poses: np.ndarray) -> np.ndarray:
    """``(N, N, 5)``: entry ``[i, j]`` is agent ``j``'s pose feature row in agent ``i``'s frame."""
    dx = poses[None, :, 0] - poses[:, None, 0]
    dy = poses[None, :, 1] - poses[:, None, 1]
    rho = np.hypot(dx, dy)
    theta = np.where(rho > 0.0, wrap_angle(np.arctan2(dy, dx) - poses[:, None, 2]), 0.0)
    phi = poses[None, :, 2] - poses[:, None, 2]
    return np.stack([rho * RHO_OBS_SCALE, np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi)], axis=-1)


def pose_rows(poses: np.ndarray) -> np.ndarray:
    """``(N, MAX_AGENTS, 5)`` float32: every present agent's padded ``poses`` rows."""
    n = len(poses)
    out = np.zeros((n, MAX_AGENTS, POSE_FEATURES), dtype=np.float32)
    out[:, :n] = pairwise_poses(poses)
    return out


def make_state(
    pose_rows: np.ndarray, n: int, tracker_action: int | None, is_tracker: bool
) -> dict[str, np.ndarray]:
    """One agent's grounded-state dict from its ``(MAX_AGENTS, 5)`` rows."""
    mask = np.zeros(MAX_AGENTS, dtype=np.float32)
    mask[:n] = 1.0
    onehot = np.zeros(NUM_ACTIONS, dtype=np.float32)
    if not is_tracker and tracker_action is not None:
        onehot[tracker_action] = 1.0
    return {"poses": pose_rows, "mask": mask, "tracker_action": onehot}


def with_tracker_action(obs: dict[str, np.ndarray], action: int) -> dict[str, np.ndarray]:
    """A copy of a target or distractor observation carrying the tracker's action of this step."""
    onehot = np.zeros(NUM_ACTIONS, dtype=np.float32)
    onehot[int(action)] = 1.0
    return {**obs, "tracker_action": onehot}
