"""Numbers of the game, as fixed by the SPEC (paper plus the authors' reference code).

Units: metres, seconds, radians (degrees only where a name says so).
"""

from __future__ import annotations

import math

import numpy as np

#: Control period (10 Hz).
DT = 0.1
#: Episode length limit, in steps.
MAX_STEPS = 500
#: The target must stay out of view this many consecutive steps for the episode to end ("lost").
LOST_STEPS = 50
#: Maximum number of distractors the game supports.
MAX_DISTRACTORS = 4
#: Tracker + target + distractors.
MAX_AGENTS = 2 + MAX_DISTRACTORS

#: Discrete(7) action table: (linear m/s, angular deg/s).
ACTION_TABLE_DEG = np.array(
    [
        [2.0, 0.0],  # 0 forward
        [-2.0, 0.0],  # 1 backward
        [1.0, 20.0],  # 2 forward + turn left
        [1.0, -20.0],  # 3 forward + turn right
        [0.0, 45.0],  # 4 turn left
        [0.0, -45.0],  # 5 turn right
        [0.0, 0.0],  # 6 no-op
    ],
    dtype=np.float64,
)
#: The same table with the angular speed in rad/s.
ACTION_TABLE = np.column_stack([ACTION_TABLE_DEG[:, 0], np.deg2rad(ACTION_TABLE_DEG[:, 1])])
NUM_ACTIONS = len(ACTION_TABLE)
ACTION_NAMES = ("forward", "backward", "forward_left", "forward_right", "left", "right", "noop")
#: Action remap under a horizontal (left-right) image flip.
FLIP_ACTIONS = np.array([0, 1, 3, 2, 5, 4, 6], dtype=np.int64)

#: Smoothing filter on learned agents: v_t = ALPHA * v_{t-1} + (1 - ALPHA) * v_cmd.
SMOOTHING_ALPHA = 0.6
#: The tracker's ``motion`` readings (``EnvConfig.tracker_motion``, issue 14): its smoothed velocity
#: divided by these (m/s, rad/s: the forward speed and the turn rate of the action table), and a
#: blocked flag; the Box bound covers the per-episode speed scales (at most 1.2).
MOTION_SCALE = (2.0, math.radians(45.0))
MOTION_FEATURES = 3
MOTION_BOUND = 2.0
#: Per-episode speed scale ranges (linear, angular).
LINEAR_SCALE_RANGE = (0.8, 1.2)
ANGULAR_SCALE_RANGE = (0.7, 1.2)

#: Expected relative pose of the target and the normalisers of the reward distance.
RHO_STAR = 2.5
RHO_MAX = 2.5
THETA_STAR = 0.0
THETA_MAX = math.radians(45.0)
#: Collision penalty, per agent and step.
COLLISION_PENALTY = -1.0
#: Which contacts cost ``COLLISION_PENALTY`` (every contact blocks the move either way):
#: ``"contact"`` (a player's body touching anything: another player, a wall, an obstacle; the rule
#: every pool here was trained with) or ``"players"`` (only another player's body, as the reference
#: environment counts collisions, against other players only; walls and obstacles just stop).
COLLISION_RULES = ("contact", "players")

#: Camera: horizontal field of view and visibility range.
FOV_DEG = 90.0
HALF_FOV = math.radians(FOV_DEG / 2.0)
VIEW_RANGE = 7.0
#: How "in view" is decided: ``"rays"`` (in the cone and range, and a ray from the camera to the
#: player's legs, torso or head hits it first), ``"pixels"`` (in range, and at least
#: ``VISIBLE_PIXEL_FRACTION`` of the tracker's image shows it, read from the renderer's
#: segmentation mask: what the camera shows, partial occlusion included; one extra render a step)
#: or ``"cone"`` (in the 90-degree cone and the 7 m range, occlusion ignored: the SPEC's definition,
#: and the reference environment's, whose lost test reads only distance and angle).
VISIBILITY_RULES = ("rays", "pixels", "cone")
#: 20 pixels of a 120x120 image: about a third of a player standing at the 7 m range (50 to 80
#: pixels there); a player 3 m ahead right behind another shows about 14 (its edges), and is hidden.
VISIBLE_PIXEL_FRACTION = 20 / 120**2
#: Range readings of the tracker's grounded state (``EnvConfig.range_readings``, issue 14): rays from
#: the tracker's centre at ``RANGE_HEIGHT`` m, evenly spaced around it (the first straight ahead,
#: then counter-clockwise), that hit only walls and obstacles; each reads ``1 - distance / RANGE_MAX``
#: of the first hit, 0 where nothing is within ``RANGE_MAX`` m.
RANGE_MAX = 5.0
RANGE_HEIGHT = 0.5
MAX_RANGE_READINGS = 32
#: The egocentric occupancy grid of the tracker's grounded state (``EnvConfig.occupancy_grid``,
#: issue 39): ``N x N`` cells over a square of ``OCCUPANCY_SIDE`` m centred on the tracker, in its
#: frame; each reads the fraction of its ``OCCUPANCY_SUBSAMPLES**2`` sample points that a wall or an
#: obstacle covers (:func:`sb3_avt.envs.occupancy.egocentric_grid`).
OCCUPANCY_SIDE = 6.0
OCCUPANCY_SUBSAMPLES = 3
MIN_OCCUPANCY_CELLS = 3
MAX_OCCUPANCY_CELLS = 32
#: The target memory of the tracker's grounded state (``EnvConfig.target_memory``, issue 39): where
#: it last saw the target, in its current frame ``(rho / 2.5, cos theta, sin theta)``, and the steps
#: since then over ``LOST_STEPS`` (0: seen now; 1: the episode ends when it stays unseen).
TARGET_MEMORY_FEATURES = 4
#: Random obstacles (``EnvConfig.random_obstacles``, issue 12: the unseen scenes have buildings and
#: cars, the training room nothing): box sizes, half extents and heights in metres, drawn once per
#: world from a fixed generator for a bank of ``2 * count`` boxes, of which each episode places
#: ``count`` at random; and the clearance they keep from the walls (a player fits between).
MAX_RANDOM_OBSTACLES = 8
RANDOM_OBSTACLE_HALF = (0.25, 0.75)
RANDOM_OBSTACLE_HEIGHT = (0.6, 2.4)
RANDOM_OBSTACLE_WALL_GAP = 0.6
#: Scale of rho in the grounded state (ref: 1 / 2.5 m).
RHO_OBS_SCALE = 1.0 / 2.5
#: Bound of every pose feature in the grounded state (``-MAX_RHO_OBS..MAX_RHO_OBS``): the scaled
#: distance ``rho / 2.5`` reaches it at 50 m, beyond the diagonal of every scene (tests/test_scenes.py).
MAX_RHO_OBS = 20.0

#: Success: the target seen in at least SUCCESS_SEEN of the last SUCCESS_WINDOW steps at the end.
SUCCESS_WINDOW = 10
SUCCESS_SEEN = 3
#: Mislead: a distractor's score beats the target's by more than MISLEAD_MARGIN ...
MISLEAD_MARGIN = 1.0
#: ... in more than half of the last MISLEAD_WINDOW steps of a failed episode.
MISLEAD_WINDOW = 50

#: Player body: a 1.7 m figure whose collision shape is a cylinder of this radius.
PLAYER_HEIGHT = 1.7
PLAYER_RADIUS = 0.25
#: Camera height on the tracker, and how far in front of its axis the camera sits.
CAMERA_HEIGHT = 1.45
CAMERA_FORWARD = PLAYER_RADIUS + 0.05

#: Scripted navigator (ref).
NAV_MAX_TURN = math.radians(30.0)
NAV_SPEED_RANGE = (0.5, 2.0)
NAV_SPEED_JITTER = 0.2
NAV_SPEED_REDRAW_P = 0.05
NAV_GOAL_RADIUS = 0.5
NAV_STUCK_DIST = 0.03
NAV_GOAL_TIMEOUT = 1000

#: Per-entry features of the grounded state: (rho, cos theta, sin theta, cos phi, sin phi).
POSE_FEATURES = 5
#: Smallest image side the visual network (and the renderer) accepts.
MIN_IMAGE_SIZE = 32
