"""The distraction-robust active tracking game as a PettingZoo ``ParallelEnv``.

Agents
    ``tracker``, ``target`` and ``distractor_0`` .. ``distractor_{k-1}``; ``possible_agents`` holds the
    most distractors the configured range allows, each episode draws its own count ``k``. Roles in
    ``scripted`` are driven by the built-in navigator and are not agents (``Nav-x`` settings).

Actions
    ``Discrete(7)`` for every agent: forward 2 m/s, backward, forward + left (1 m/s, 20 deg/s),
    forward + right, turn left 45 deg/s, turn right, no-op; a dict with one int (Python or numpy
    integer) per live agent, where ``2.5``, ``"2"``, ``True`` or ``array([3])`` raise
    ``ValueError``. Commands pass the smoothing filter
    ``v_t = 0.6 v_{t-1} + 0.4 v_cmd`` and a per-episode speed scale (linear x U(0.8, 1.2), angular
    x U(0.7, 1.2)). Control runs at 10 Hz.

Observations
    Target and distractors: the grounded state (``observations.py``). Tracker: the grounded state,
    its 120x120 first-person RGB image, or both (``observation=``); its grounded state may also hold
    range readings (``ranges``), its own ``motion``, an egocentric ``occupancy`` grid of walls and
    obstacles and a ``target_memory`` (where and how long ago it last saw the target), each only
    when its ``EnvConfig`` argument asks for it.

Rewards (SPEC section 2)
    With ``d(1,j) = |rho_j - 2.5| / 2.5 + |theta_j| / 45deg`` in the tracker's polar frame:
    tracker ``1 - d(1,target)``, target the negative of that, distractor ``j`` the target's reward
    minus ``d(1,j)``; every agent whose body touches another player, a wall or an obstacle gets
    -1 on that step. Worked example: the target 3.0 m ahead at 9 deg left gives ``d = 0.2 + 0.2``,
    so the tracker gets 0.6, the target -0.6, a distractor with ``d = 1.5`` gets -2.1.

Episode end
    Terminated for all when the target has been out of the tracker's view (90-degree cone, 7 m, not
    occluded) for 50 consecutive steps; truncated at ``max_steps`` (500).

Info
    The tracker's info carries ``target_visible``, ``distractors_in_view``, ``mislead`` (a distractor's
    score ``1 - d`` beats the target's by more than 1), ``lost_steps``, ``collision``,
    ``num_distractors``, ``step``; every agent's info carries ``collision``.

Arguments
    See :class:`sb3_avt.envs.config.EnvConfig`. ``reset(options={"num_distractors": k})`` fixes the
    episode's count within the configured range; other option keys are ignored with a warning.
    After ``close()``, ``reset`` and ``step`` raise :class:`EnvClosedError`.

Version history
    v0: first release. Later additions (issues 12, 14, 39) are options whose defaults keep v0's spaces
    and episodes.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.error import ClosedEnvironmentError
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from sb3_avt.envs.config import EnvConfig
from sb3_avt.envs.constants import (
    COLLISION_PENALTY,
    LOST_STEPS,
    MISLEAD_MARGIN,
    NUM_ACTIONS,
    RHO_STAR,
)
from sb3_avt.envs.dynamics import (
    check_action,
    command_of,
    draw_speed_scales,
    integer_value,
    integrate,
    smooth,
)
from sb3_avt.envs.geometry import game_rewards, relative_polar, tracking_distance
from sb3_avt.envs.labels import label_lookup, label_map
from sb3_avt.envs.navigator import Navigator
from sb3_avt.envs.observations import (
    both_space,
    image_space,
    make_state,
    memory_readings,
    motion_readings,
    pose_rows,
    state_space,
)
from sb3_avt.envs.occupancy import egocentric_grid, egocentric_points
from sb3_avt.envs.scenes import get_scene
from sb3_avt.envs.world import World

TRACKER, TARGET = "tracker", "target"
#: The keys ``reset(options=...)`` understands.
RESET_OPTIONS = ("num_distractors",)


class EnvClosedError(ClosedEnvironmentError, RuntimeError):
    """``reset``, ``step`` or a render of an env after its ``close()``."""

    @classmethod
    def calling(cls, method: str) -> EnvClosedError:
        """The error of calling ``method`` on a closed env."""
        return cls(
            f"{method}() called on a closed env: close() released its PyBullet client; build a new env"
        )


def distractor_name(j: int) -> str:
    return f"distractor_{j}"


class TrackingParallelEnv(ParallelEnv):
    """Tracker versus target and distractors in a PyBullet scene. See the module docstring."""

    metadata = {
        "name": "sb3_avt_tracking_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 10,  # one step is DT = 0.1 s
        "is_parallelizable": True,
    }

    def __init__(
        self, config: EnvConfig | None = None, render_mode: str | None = None, **kwargs: Any
    ) -> None:
        self._closed = False
        if config is None:
            config = EnvConfig(**kwargs)
        elif kwargs:
            raise TypeError(f"pass either config or keyword arguments, not both (got {sorted(kwargs)})")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"unknown render_mode {render_mode!r}; valid: None, 'rgb_array'")
        self.config = config
        self.render_mode = render_mode
        self.scene = self._base_scene = get_scene(config.scene)  # scene: this episode's layout
        self._low, self._high = config.distractor_range
        self._num_players = 2 + self._high
        names = [TRACKER, TARGET] + [distractor_name(j) for j in range(self._high)]
        self._names = names
        self._learned = np.array(
            [True, "target" not in config.scripted] + ["distractor" not in config.scripted] * self._high
        )
        self.possible_agents = [n for n, learned in zip(names, self._learned, strict=True) if learned]
        self.agents: list[str] = []
        self._index = {n: k for k, n in enumerate(names)}
        readings = (config.range_readings, config.tracker_motion, config.occupancy_grid, config.target_memory)
        self._tracker_space = {
            "state": state_space(*readings),
            "image": image_space(config.image_size),
            "both": both_space(config.image_size, *readings),
        }[config.observation]
        self._state_space = state_space()
        self._action_space = spaces.Discrete(NUM_ACTIONS)
        self.world = World(
            self.scene, self._num_players, config.image_size, config.renderer, config.obstacle_range[1]
        )
        self._grid_points = egocentric_points(config.occupancy_grid) if config.occupancy_grid else None
        self.np_random, _ = seeding.np_random(None)
        self._needs_image = config.observation in ("image", "both")
        #: Keep the segmentation of every rendered view, for :meth:`tracker_labels` (training data of
        #: the DAgger sampler; the same render call gives it, nothing is observed from it).
        self.record_labels = False
        self._segmentation: np.ndarray | None = None
        self.num_distractors = 0
        self.poses = np.zeros((0, 3))

    # -- spaces -------------------------------------------------------------------------------------
    @functools.cache  # noqa: B019 - spaces are per-env constants, cached as PettingZoo advises
    def observation_space(self, agent: str) -> spaces.Space:
        self._check_agent(agent)
        return self._tracker_space if agent == TRACKER else self._state_space

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> spaces.Space:
        self._check_agent(agent)
        return self._action_space

    def _check_agent(self, agent: str) -> None:
        if agent not in self.possible_agents:
            raise ValueError(f"unknown agent {agent!r}; valid: {self.possible_agents}")

    @property
    def closed(self) -> bool:
        """Whether ``close()`` has released the PyBullet client (the env cannot be used again)."""
        return self._closed

    def _check_open(self, method: str) -> None:
        if self._closed:
            raise EnvClosedError.calling(method)

    # -- episode ------------------------------------------------------------------------------------
    def _reset_count(self, options: Mapping[str, Any] | None) -> int | None:
        """The distractor count ``options`` asks for (``None``: draw it), checked before anything changes."""
        if options is None:
            return None
        if not isinstance(options, Mapping):
            raise TypeError(f"options must be a dict or None, got {type(options).__name__}")
        unknown = [k for k in options if k not in RESET_OPTIONS]
        # A warning, not an error: PettingZoo's parallel_api_test resets with options={"options": 1}.
        if unknown:
            warnings.warn(
                f"reset options {unknown} unknown, ignored; valid: {list(RESET_OPTIONS)}", stacklevel=3
            )
        if "num_distractors" not in options:
            return None
        value = options["num_distractors"]
        n = integer_value(value)
        if n is None:
            raise ValueError(
                f"options['num_distractors']={value!r} invalid; valid: an int in {self._low}..{self._high}"
            )
        if not self._low <= n <= self._high:
            raise ValueError(
                f"options['num_distractors']={n} outside this env's range {self._low}..{self._high}"
            )
        return n

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self._check_open("reset")
        asked = self._reset_count(options)
        if seed is not None:
            self.np_random, _ = seeding.np_random(seed)
        rng = self.np_random
        n = int(rng.integers(self._low, self._high + 1))  # drawn even when asked: the same stream follows
        if asked is not None:
            n = asked
        self.num_distractors = n
        self._active = 2 + n
        self.agents = [a for a in self._names[: self._active] if a in self.possible_agents]
        low, high = self.config.obstacle_range
        if high:  # no draws otherwise: the episodes of every seed as before
            c = self.config
            wide = c.augment and c.augment_looks == "wide" and self._base_scene.augmentable
            count = high if low == high else int(rng.integers(low, high + 1))  # a fixed count: no draw
            boxes = self.world.place_random_obstacles(rng, wide, count)
            self.scene = replace(self._base_scene, obstacles=self._base_scene.obstacles + boxes)
        self.poses = self._spawn(rng)
        self._scales = draw_speed_scales(rng, self._active)
        self._velocity = np.zeros((self._active, 2))
        self._navigators = {
            k: Navigator(self.scene, np.random.default_rng(rng.integers(2**63)))
            for k in range(1, self._active)
            if not self._learned[k]
        }
        for k, nav in self._navigators.items():
            nav.reset(self.poses[k])
        self.world.set_appearance(rng, self.config.augment, self._active, self.config.augment_looks)
        self.world.place(self.poses, self._active)
        self._step = 0
        self._lost = 0
        self._tracker_action: int | None = None
        self._collided = np.zeros(self._active, dtype=bool)
        self._measure()
        self._last_seen = self.poses[1, :2].copy()  # the spawn puts the target in view
        return self._observations(), self._infos()

    def _spawn(self, rng: np.random.Generator) -> np.ndarray:
        """Tracker anywhere free; target 2-3 m ahead, inside the view and not occluded; distractors anywhere."""
        scene = self.scene
        poses = np.zeros((self._active, 3))
        for _ in range(200):
            poses[0, :2] = scene.sample_free(rng, clearance=0.6)
            poses[0, 2] = rng.uniform(-np.pi, np.pi)
            rho = rng.uniform(RHO_STAR - 0.5, RHO_STAR + 0.5)
            bearing = poses[0, 2] + rng.uniform(-np.pi / 12, np.pi / 12)
            poses[1, :2] = poses[0, :2] + rho * np.array([np.cos(bearing), np.sin(bearing)])
            if not scene.is_free(poses[1, :2], clearance=0.6):
                continue
            poses[1, 2] = rng.uniform(-np.pi, np.pi)
            for k in range(2, self._active):
                poses[k, :2] = scene.sample_free(rng, clearance=0.4, avoid=poses[:k, :2], avoid_radius=1.0)
                poses[k, 2] = rng.uniform(-np.pi, np.pi)
            self.world.place(poses, self._active)
            rho_all, theta_all, _ = relative_polar(poses, 0)
            if self.world.visible(poses, rho_all, theta_all, self._active)[1]:
                return poses
        raise RuntimeError(f"scene {scene.name!r}: could not place the target in the tracker's view")

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        self._check_open("step")
        if not isinstance(actions, Mapping):
            raise TypeError(
                f"actions must be a dict of agent -> int action, got {type(actions).__name__}; "
                f"live agents: {self.agents}"
            )
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for agents {missing}; every live agent needs one")
        unknown = [a for a in actions if a not in self.agents]
        if unknown:
            raise ValueError(
                f"actions given for agents {unknown} that are not live; live agents: {self.agents}"
            )
        active = self._active
        velocity = self._velocity.copy()
        learned = [self._index[a] for a in self.agents]
        discrete = np.array([check_action(a, actions[a]) for a in self.agents], dtype=np.int64)
        velocity[learned] = smooth(self._velocity[learned], command_of(discrete, self._scales[learned]))
        for k, nav in self._navigators.items():
            velocity[k] = nav.command(self.poses[k])
        self._velocity = velocity
        self._tracker_action = int(discrete[0])

        proposal = integrate(self.poses, velocity)
        self.world.place(proposal, active)
        collided, with_player = self.world.contacts(active)
        if collided.any():
            # A body that ran into something keeps its new heading but not its new position.
            proposal[collided, :2] = self.poses[collided, :2]
            self.world.place(proposal, active)
        self.poses = proposal
        self._collided = collided
        self._step += 1
        self._measure()
        self._lost = 0 if self._visible[1] else self._lost + 1
        if self._visible[1]:
            self._last_seen = self.poses[1, :2].copy()

        penalised = collided if self.config.collision == "contact" else with_player
        penalty = np.where(with_player, self.config.player_contact_penalty, COLLISION_PENALTY)
        r = game_rewards(self._d, penalised, penalty)
        rewards = {a: float(r[self._index[a]]) for a in self.agents}
        terminated = self._lost >= LOST_STEPS
        truncated = not terminated and self._step >= self.config.max_steps
        terminations = {a: terminated for a in self.agents}
        truncations = {a: truncated for a in self.agents}
        observations, infos = self._observations(), self._infos()
        if terminated or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    # -- measurement and observation ------------------------------------------------------------------
    def _measure(self) -> None:
        """Tracker-centric polar coordinates, distances and visibility of the current poses."""
        rho, theta, _ = relative_polar(self.poses, 0)
        self._rho, self._theta = rho, theta
        self._d = tracking_distance(rho, theta)
        self._image: np.ndarray | None = None
        self._segmentation = None
        if self.config.visibility == "pixels":  # one render gives both the mask and the tracker's image
            self._image, mask = self.world.render(self.poses[0], segmentation=True)
            self._segmentation = mask
            self._visible = self.world.visible_in_image(mask, rho, self._active)
        elif self.config.visibility == "cone":
            self._visible = self.world.visible_in_cone(rho, theta, self._active)
        else:
            self._visible = self.world.visible(self.poses, rho, theta, self._active)

    def _observations(self) -> dict[str, Any]:
        rows = pose_rows(self.poses)
        obs: dict[str, Any] = {}
        for a in self.agents:
            k = self._index[a]
            obs[a] = make_state(rows[k], self._active, self._tracker_action, k == 0)
        if self.config.range_readings and TRACKER in obs:
            obs[TRACKER]["ranges"] = self.world.ranges(self.poses[0], self.config.range_readings)
        if self.config.tracker_motion and TRACKER in obs:
            obs[TRACKER]["motion"] = motion_readings(self._velocity[0], bool(self._collided[0]))
        if self._grid_points is not None and TRACKER in obs:
            obs[TRACKER]["occupancy"] = egocentric_grid(self.scene, self.poses[0], self._grid_points)
        if self.config.target_memory and TRACKER in obs:
            obs[TRACKER]["target_memory"] = memory_readings(self.poses[0], self._last_seen, self._lost)
        if self._needs_image:
            image = self.tracker_view()
            obs[TRACKER] = image if self.config.observation == "image" else {**obs[TRACKER], "image": image}
        return obs

    def _infos(self) -> dict[str, dict]:
        infos = {a: {"collision": bool(self._collided[self._index[a]])} for a in self.agents}
        if TRACKER in infos:
            infos[TRACKER].update(self.tracker_status())
        return infos

    def tracker_status(self) -> dict[str, Any]:
        """What evaluation needs from the current step (also in the tracker's info)."""
        score = 1.0 - self._d
        distractor_scores = score[2:]
        best = float(distractor_scores.max()) if len(distractor_scores) else -np.inf
        return {
            "target_visible": bool(self._visible[1]),
            "distractors_in_view": int(self._visible[2:].sum()),
            "mislead": bool(best > score[1] + MISLEAD_MARGIN),
            "lost_steps": self._lost,
            "collision": bool(self._collided[0]),
            "num_distractors": self.num_distractors,
            "step": self._step,
            "target_rho": float(self._rho[1]),
            "target_theta": float(self._theta[1]),
        }

    def tracker_view(self) -> np.ndarray:
        """The tracker's current first-person image (rendered at most once per step)."""
        self._check_open("tracker_view")
        if self._image is None:
            if self.record_labels:
                self._image, self._segmentation = self.world.render(self.poses[0], segmentation=True)
            else:
                self._image = self.world.render(self.poses[0])
        return self._image

    def tracker_labels(self) -> np.ndarray:
        """The classes of :mod:`~sb3_avt.envs.labels` for every pixel of :meth:`tracker_view`, ``(H, W)`` uint8.

        Privileged training data (never part of an observation). Costs nothing beyond the view's
        render when :attr:`record_labels` is set (the segmentation comes from the same call), one
        more render otherwise.
        """
        self._check_open("tracker_labels")
        if self._segmentation is None:
            self._image, self._segmentation = self.world.render(self.poses[0], segmentation=True)
        w, seg = self.world, self._segmentation
        lut = label_lookup(w.floor, w.players, self._active, max(int(seg.max()), w.floor, *w.players) + 1)
        return label_map(seg, lut)

    def target_box(self) -> tuple[int, int, int, int] | None:
        """Box ``(x, y, w, h)`` in pixels around the target's pixels in the tracker's current view.

        Privileged (read from the renderer's segmentation mask, one extra render): for initialising
        passive trackers at the first frame. ``None`` when no pixel of the target is in view.
        """
        self._check_open("target_box")
        _, mask = self.world.render(self.poses[0], segmentation=True)
        ys, xs = np.nonzero(mask == self.world.players[1])
        if len(xs) == 0:
            return None
        x, y = int(xs.min()), int(ys.min())
        return x, y, int(xs.max()) - x + 1, int(ys.max()) - y + 1

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        return self.tracker_view()

    def set_world_poses(self, poses: np.ndarray) -> None:
        """Teleport the present players to ``poses`` (``(2 + k, 3)``: x, y, yaw) and re-measure.

        For scripted scenarios and tests; velocities are kept, the lost counter is not touched.
        """
        self._check_open("set_world_poses")
        poses = np.asarray(poses, dtype=np.float64)
        if poses.shape != (self._active, 3):
            raise ValueError(f"poses must have shape ({self._active}, 3) for this episode, got {poses.shape}")
        self.poses = poses.copy()
        self.world.place(self.poses, self._active)
        self._measure()

    def world_poses(self) -> np.ndarray:
        """World poses ``(x, y, yaw)`` of the present players, tracker first."""
        return self.poses.copy()

    @property
    def visible(self) -> np.ndarray:
        """Per present player, whether the tracker sees it now (row 0, the tracker, is False)."""
        return self._visible.copy()

    # Read-only views of the step's physics and reward terms, for diagnostics (results/teacher_levers).
    @property
    def num_players(self) -> int:
        """Players present this episode: the tracker, the target and the distractors."""
        return self._active

    @property
    def collided(self) -> np.ndarray:
        """Per present player, whether its last move touched something (it kept its position)."""
        return self._collided.copy()

    @property
    def velocities(self) -> np.ndarray:
        """Per present player, the smoothed ``(linear, angular)`` velocity of its last move."""
        return self._velocity.copy()

    @property
    def distances(self) -> np.ndarray:
        """Per present player, its distance from the tracker ``rho`` (m; row 0, the tracker, is 0)."""
        return self._rho.copy()

    @property
    def tracking_errors(self) -> np.ndarray:
        """Per present player, the reward's error term ``d(1, i)``: the tracker's reward is
        ``1 - tracking_errors[1]`` before a contact's penalty (row 0 is unused)."""
        return self._d.copy()

    def close(self) -> None:
        """Release the PyBullet client (idempotent); the env cannot be reset or stepped after it."""
        if getattr(self, "world", None) is not None:
            self.world.close()
        self._closed = True

    def __del__(self) -> None:
        self.close()
