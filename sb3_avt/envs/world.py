"""The PyBullet side of the game: bodies, appearances, contacts, visibility rays and the camera.

Players are kinematic: ``tracking_env`` integrates their motion, and this module places the bodies,
asks Bullet's collision detection which of them touch something (real contacts between the
collision shapes, not a distance rule), casts rays for occlusion and renders the tracker's view.
One ``World`` owns one DIRECT client and releases it in ``close``.
"""

from __future__ import annotations

import contextlib
import math
import os
import pkgutil
import warnings

import numpy as np
import pybullet as pb

from sb3_avt.envs.constants import (
    CAMERA_FORWARD,
    CAMERA_HEIGHT,
    FOV_DEG,
    HALF_FOV,
    PLAYER_HEIGHT,
    PLAYER_RADIUS,
    RANDOM_OBSTACLE_HALF,
    RANDOM_OBSTACLE_HEIGHT,
    RANDOM_OBSTACLE_WALL_GAP,
    RANGE_HEIGHT,
    RANGE_MAX,
    VIEW_RANGE,
    VISIBLE_PIXEL_FRACTION,
)
from sb3_avt.envs.scenes import Box, SceneSpec
from sb3_avt.envs.textures import texture_files

# Collision groups: players touch players and static geometry; nothing touches the floor.
_PLAYER, _STATIC = 1, 2
#: Heights (m) of the points on a player that the visibility rays aim at: legs, torso, head.
_RAY_HEIGHTS = (0.45, 1.0, 1.55)
#: Contact depth (m) below which two shapes count as colliding (Bullet reports near misses too).
_CONTACT_DEPTH = -1e-3
_SKIN = (0.85, 0.66, 0.52, 1.0)
_DEFAULT_LIGHT = {
    "lightDirection": (1.0, 1.0, 3.0),
    "lightColor": (1.0, 1.0, 1.0),
    "lightAmbientCoeff": 0.6,
    "lightDiffuseCoeff": 0.35,
    "lightSpecularCoeff": 0.05,
}


def _yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


class World:
    """Bodies and sensors of one scene in one PyBullet DIRECT client.

    Args:
        scene: the layout to build.
        num_players: bodies to create (tracker, target and the most distractors any episode uses).
        image_size: side of the square first-person image.
        renderer: ``"tiny"`` (CPU TinyRenderer), ``"egl"`` (GPU, needs the EGL plugin) or ``"auto"``.
        random_obstacles: boxes :meth:`place_random_obstacles` puts into the scene each episode.
    """

    def __init__(
        self,
        scene: SceneSpec,
        num_players: int,
        image_size: int,
        renderer: str = "auto",
        random_obstacles: int = 0,
    ) -> None:
        self.scene = scene
        self.num_players = num_players
        self.image_size = image_size
        self.random_obstacles = random_obstacles
        self.client = pb.connect(pb.DIRECT)
        try:
            self._build()
            self._build_random_obstacles()
            self._renderer = self._setup_renderer(renderer)
        except Exception:
            pb.disconnect(self.client)
            raise
        self.light = dict(_DEFAULT_LIGHT)
        self._wide: tuple[list[int], list[int], list[int]] | None = None
        self._projection = pb.computeProjectionMatrixFOV(
            FOV_DEG, 1.0, 0.05, 40.0, physicsClientId=self.client
        )

    # -- construction -----------------------------------------------------------------------------
    def _box(self, pos, half, texture: int | None, group: int, mask: int, rgba=(1, 1, 1, 1)) -> int:
        c = self.client
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=c)
        body = pb.createMultiBody(0, col, vis, pos, physicsClientId=c)
        pb.setCollisionFilterGroupMask(body, -1, group, mask, physicsClientId=c)
        if texture is not None:
            pb.changeVisualShape(body, -1, textureUniqueId=texture, physicsClientId=c)
        return body

    def _load(self, family: str) -> list[int]:
        return [pb.loadTexture(path, physicsClientId=self.client) for path in texture_files(family)]

    def _surface(
        self,
        origin,
        u,
        v,
        texture: int,
        tile: float = 2.5,
        texels_per_m: float = 1.0,
        collision: int = -1,
        base=(0.0, 0.0, 0.0),
    ) -> int:
        """A visual-only rectangle ``origin + a u + b v`` (a, b in [0, 1]) facing ``u x v``.

        It is split into tiles of about ``tile`` metres: TinyRenderer rasterises each triangle over its
        screen bounding box, so big triangles (above all those reaching behind the camera) cost far
        more than a few small ones; this makes rendering about 25 % faster than plain boxes.
        """
        o, u, v = (np.asarray(x, dtype=np.float64) for x in (origin, u, v))
        o = o - np.asarray(base, dtype=np.float64)
        nu = max(1, math.ceil(np.linalg.norm(u) / tile))
        nv = max(1, math.ceil(np.linalg.norm(v) / tile))
        ru, rv = np.linalg.norm(u) * texels_per_m / 2.0, np.linalg.norm(v) * texels_per_m / 2.0
        verts, uvs, idx = [], [], []
        for i in range(nu + 1):
            for j in range(nv + 1):
                verts.append((o + u * i / nu + v * j / nv).tolist())
                uvs.append([ru * i / nu, rv * j / nv])
        for i in range(nu):
            for j in range(nv):
                a, b = i * (nv + 1) + j, (i + 1) * (nv + 1) + j
                idx += [a, b, b + 1, a, b + 1, a + 1]
        normal = np.cross(u, v)
        normal = (normal / np.linalg.norm(normal)).tolist()
        vis = pb.createVisualShape(
            pb.GEOM_MESH,
            vertices=verts,
            indices=idx,
            uvs=uvs,
            normals=[normal] * len(verts),
            physicsClientId=self.client,
        )
        body = pb.createMultiBody(0, collision, vis, base, physicsClientId=self.client)
        pb.changeVisualShape(body, -1, textureUniqueId=texture, physicsClientId=self.client)
        return body

    def _build(self) -> None:
        s, c = self.scene, self.client
        pb.setPhysicsEngineParameter(enableFileCaching=0, physicsClientId=c)
        self.tex_floor = self._load(s.floor_texture)
        self.tex_wall = self._load(s.wall_texture)
        self.tex_player = self._load(s.player_texture)
        X, Y, Z = s.half_x, s.half_y, s.wall_height
        self.floor = self._surface((-X, -Y, 0), (2 * X, 0, 0), (0, 2 * Y, 0), self.tex_floor[0])
        # Walls: a collision box each (contacts, rays) carrying an inward-facing tiled surface.
        # The surface's first axis must be horizontal: TinyRenderer drops these meshes otherwise.
        t, w = 0.2, self.tex_wall[0]
        self.walls = []
        for pos, half, origin, u in (
            ((X + t, 0, Z / 2), (t, Y + 2 * t, Z / 2), (X, Y, 0), (0, -2 * Y, 0)),
            ((-X - t, 0, Z / 2), (t, Y + 2 * t, Z / 2), (-X, -Y, 0), (0, 2 * Y, 0)),
            ((0, Y + t, Z / 2), (X + 2 * t, t, Z / 2), (-X, Y, 0), (2 * X, 0, 0)),
            ((0, -Y - t, Z / 2), (X + 2 * t, t, Z / 2), (X, -Y, 0), (-2 * X, 0, 0)),
        ):
            col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
            body = self._surface(origin, u, (0, 0, Z), w, collision=col, base=pos)
            pb.setCollisionFilterGroupMask(body, -1, _STATIC, _PLAYER, physicsClientId=c)
            self.walls.append(body)
        families = {b.texture for b in s.obstacles}
        obstacle_tex = {f: self._load(f) for f in families}
        self.obstacles = [
            self._box(
                (b.x, b.y, b.h / 2),
                (b.hx, b.hy, b.h / 2),
                obstacle_tex[b.texture][k % len(obstacle_tex[b.texture])],
                _STATIC,
                _PLAYER,
            )
            for k, b in enumerate(s.obstacles)
        ]
        self.players = [self._player() for _ in range(self.num_players)]
        self._player_index = {b: k for k, b in enumerate(self.players)}

    def _build_random_obstacles(self) -> None:
        """The bank of ``2 * random_obstacles`` boxes (sizes from a fixed generator: every world has
        the same bank), parked below the floor until an episode places them."""
        sizes = np.random.default_rng(20261216).uniform(
            (RANDOM_OBSTACLE_HALF[0],) * 2 + (RANDOM_OBSTACLE_HEIGHT[0],),
            (RANDOM_OBSTACLE_HALF[1],) * 2 + (RANDOM_OBSTACLE_HEIGHT[1],),
            size=(2 * self.random_obstacles, 3),
        )
        self._bank_sizes = sizes
        self._bank = [
            self._box((0.0, 200.0 + 5.0 * k, -20.0), (hx, hy, h / 2), self.tex_wall[0], _STATIC, _PLAYER)
            for k, (hx, hy, h) in enumerate(sizes)
        ]

    def place_random_obstacles(
        self, rng: np.random.Generator, wide: bool = False, count: int | None = None
    ) -> tuple[Box, ...]:
        """Put ``count`` (``None``: ``random_obstacles``, at most that) boxes of the bank at random
        places of the scene this episode.

        Each keeps ``RANDOM_OBSTACLE_WALL_GAP`` from the walls and may touch or overlap the others;
        its texture is one of the scene's wall textures, or with ``wide`` of the ``wide_wall`` family.
        Returns them as :class:`~sb3_avt.envs.scenes.Box` rows, for the scene whose free space the
        episode's spawns and the navigator's goals are drawn from."""
        c, s = self.client, self.scene
        count = self.random_obstacles if count is None else count
        if not 0 <= count <= self.random_obstacles:
            raise ValueError(
                f"count={count!r} invalid; valid: 0..{self.random_obstacles} (this world's bank)"
            )
        picked = set(rng.choice(len(self._bank), size=count, replace=False).tolist())
        textures = self._wide_textures()[2] if wide else self.tex_wall
        boxes = []
        for k, body in enumerate(self._bank):
            if k not in picked:
                pb.resetBasePositionAndOrientation(
                    body, (0.0, 200.0 + 5.0 * k, -20.0), (0, 0, 0, 1), physicsClientId=c
                )
        for k in sorted(picked):
            hx, hy, h = self._bank_sizes[k]
            gap = RANDOM_OBSTACLE_WALL_GAP
            x = float(rng.uniform(-s.half_x + gap + hx, s.half_x - gap - hx))
            y = float(rng.uniform(-s.half_y + gap + hy, s.half_y - gap - hy))
            body = self._bank[k]
            pb.resetBasePositionAndOrientation(body, (x, y, h / 2), (0, 0, 0, 1), physicsClientId=c)
            tex = textures[int(rng.integers(len(textures)))]
            pb.changeVisualShape(body, -1, textureUniqueId=tex, physicsClientId=c)
            boxes.append(Box(x, y, float(hx), float(hy), float(h), "random"))
        return tuple(boxes)

    def _player(self) -> int:
        """A 1.7 m figure: two legs, a torso with arms, a head; collision shape a cylinder."""
        c = self.client
        vis = pb.createVisualShapeArray(
            shapeTypes=[pb.GEOM_BOX, pb.GEOM_BOX, pb.GEOM_BOX, pb.GEOM_SPHERE],
            halfExtents=[[0.08, 0.08, 0.42], [0.08, 0.08, 0.42], [0.13, 0.24, 0.32], [0, 0, 0]],
            radii=[0, 0, 0, 0.12],
            visualFramePositions=[[0, 0.1, -0.43], [0, -0.1, -0.43], [0, 0, 0.2], [0, 0, 0.65]],
            rgbaColors=[[0.2, 0.2, 0.25, 1]] * 2 + [[1, 1, 1, 1], list(_SKIN)],
            physicsClientId=c,
        )
        col = pb.createCollisionShape(
            pb.GEOM_CYLINDER, radius=PLAYER_RADIUS, height=PLAYER_HEIGHT, physicsClientId=c
        )
        body = pb.createMultiBody(0, col, vis, (0, 0, -10), physicsClientId=c)
        pb.setCollisionFilterGroupMask(body, -1, _PLAYER, _PLAYER | _STATIC, physicsClientId=c)
        return body

    def _setup_renderer(self, renderer: str) -> int:
        if renderer not in ("tiny", "egl", "auto"):
            raise ValueError(f"unknown renderer {renderer!r}; valid: 'tiny', 'egl', 'auto'")
        if renderer == "tiny" or (renderer == "auto" and not os.path.exists("/dev/nvidia0")):
            return pb.ER_TINY_RENDERER
        egl = pkgutil.get_loader("eglRenderer")
        plugin = (
            pb.loadPlugin(egl.get_filename(), "_eglRendererPlugin", physicsClientId=self.client)
            if egl
            else -1
        )
        if plugin < 0:
            if renderer == "egl":
                raise RuntimeError("the EGL renderer plugin of PyBullet could not be loaded")
            warnings.warn("EGL renderer unavailable, falling back to TinyRenderer", stacklevel=2)
            return pb.ER_TINY_RENDERER
        return pb.ER_BULLET_HARDWARE_OPENGL

    # -- per episode ------------------------------------------------------------------------------
    def set_appearance(
        self, rng: np.random.Generator, augment: bool, active: int, augment_looks: str = "scene"
    ) -> None:
        """Choose player appearances, and with ``augment`` also floor/wall textures and the light.

        ``augment_looks`` (with ``augment``, in an augmentable scene): ``"scene"`` draws from the scene's
        own families, ``"wide"`` from the ``wide_*`` families (see ``EnvConfig.augment_looks``).
        """
        c = self.client
        s = self.scene
        wide = augment and s.augmentable and augment_looks == "wide"
        if wide:
            tex_player, tex_floor, tex_wall = self._wide_textures()
            # 1 to 8 looks this episode, each player wearing one of them (with replacement).
            chosen = rng.choice(len(tex_player), size=int(rng.integers(1, 9)), replace=False)
            looks = chosen[rng.integers(len(chosen), size=self.num_players)]
        else:
            tex_player, tex_floor, tex_wall = self.tex_player, self.tex_floor, self.tex_wall
            pool = min(s.distinct_appearances, len(tex_player))
            if augment or s.distinct_appearances < len(tex_player):
                # Drawn with replacement: look-alikes of the target happen.
                looks = rng.integers(pool, size=self.num_players)
            else:
                looks = np.arange(self.num_players) % pool
        for body, look in zip(self.players[:active], looks, strict=False):
            pb.changeVisualShape(body, -1, shapeIndex=2, textureUniqueId=tex_player[look], physicsClientId=c)
        if augment and s.augmentable:
            floor_tex = tex_floor[rng.integers(len(tex_floor))]
            wall_tex = tex_wall[rng.integers(len(tex_wall))]
            pb.changeVisualShape(self.floor, -1, textureUniqueId=floor_tex, physicsClientId=c)
            for w in self.walls:
                pb.changeVisualShape(w, -1, textureUniqueId=wall_tex, physicsClientId=c)
            azimuth = rng.uniform(-np.pi, np.pi)
            elevation = rng.uniform(0.3, 1.4)
            self.light = {
                "lightDirection": (math.cos(azimuth), math.sin(azimuth), math.tan(elevation)),
                "lightColor": tuple(rng.uniform(0.6, 1.0, size=3)),
                "lightAmbientCoeff": float(rng.uniform(0.4, 0.8)),
                "lightDiffuseCoeff": float(rng.uniform(0.2, 0.5)),
                "lightSpecularCoeff": float(rng.uniform(0.0, 0.1)),
            }
        self.appearance = looks[:active].copy()

    def _wide_textures(self) -> tuple[list[int], list[int], list[int]]:
        """The ``wide_*`` families' textures, loaded into this client on first use."""
        if self._wide is None:
            self._wide = (self._load("wide_player"), self._load("wide_floor"), self._load("wide_wall"))
        return self._wide

    def place(self, poses: np.ndarray, active: int) -> None:
        """Put the first ``active`` players at ``poses`` and park the rest far below the floor."""
        c = self.client
        z = PLAYER_HEIGHT / 2.0 + 0.01
        for k, body in enumerate(self.players):
            if k < active:
                x, y, yaw = poses[k]
                pb.resetBasePositionAndOrientation(body, (x, y, z), _yaw_quat(yaw), physicsClientId=c)
            else:
                pb.resetBasePositionAndOrientation(
                    body, (100.0 + 5.0 * k, 100.0, -20.0), (0, 0, 0, 1), physicsClientId=c
                )

    def contacts(self, active: int) -> tuple[np.ndarray, np.ndarray]:
        """Booleans per active player: is its body in contact with anything (another player, a wall
        or an obstacle), and is it in contact with another player."""
        c = self.client
        pb.performCollisionDetection(physicsClientId=c)
        hit = np.zeros(active, dtype=bool)
        by_player = np.zeros(active, dtype=bool)
        index = self._player_index
        for point in pb.getContactPoints(physicsClientId=c):
            if point[8] > _CONTACT_DEPTH:
                continue
            a, b = index.get(point[1]), index.get(point[2])
            for k, other in ((a, b), (b, a)):
                if k is not None and k < active:
                    hit[k] = True
                    by_player[k] |= other is not None
        return hit, by_player

    def visible(self, poses: np.ndarray, rho: np.ndarray, theta: np.ndarray, active: int) -> np.ndarray:
        """Which active players the tracker (row 0) sees: inside the 90-degree cone and the 7 m range,
        and not occluded (at least one ray from the camera to the player's legs, torso or head hits it
        first). A player whose body holds the camera fills the view: it alone is seen."""
        seen = np.zeros(active, dtype=bool)
        eye = self.camera_position(poses[0])
        # A player pressed against the tracker can hold the camera inside its collision cylinder (the
        # camera sits 0.3 m ahead of the body centre, two bodies touch at 0.5 m). Rays cast from inside
        # a shape never hit it, so without this rule that player would read as invisible and would
        # also hide nothing: the view is in fact full of it. Found because learned targets exploited
        # it (hugging the tracker counted as "lost"). Such a player is seen, and it hides the others.
        inside = np.hypot(poses[1:active, 0] - eye[0], poses[1:active, 1] - eye[1]) < PLAYER_RADIUS
        if inside.any():
            seen[1 + int(np.argmax(inside))] = True
            return seen
        candidates = [k for k in range(1, active) if rho[k] <= VIEW_RANGE and abs(theta[k]) < HALF_FOV]
        if not candidates:
            return seen
        starts, ends = [], []
        for k in candidates:
            for h in _RAY_HEIGHTS:
                starts.append(eye)
                ends.append((poses[k, 0], poses[k, 1], h))
        hits = pb.rayTestBatch(starts, ends, physicsClientId=self.client)
        n = len(_RAY_HEIGHTS)
        for j, k in enumerate(candidates):
            body = self.players[k]
            seen[k] = any(hit[0] == body for hit in hits[j * n : (j + 1) * n])
        return seen

    def ranges(self, pose: np.ndarray, count: int) -> np.ndarray:
        """``(count,)`` float32 range readings around a player at ``pose`` (``x, y, yaw``): rays from
        its centre at ``RANGE_HEIGHT`` m, the first along its heading and the others evenly spaced
        counter-clockwise, that hit walls and obstacles only (players are in another collision group
        and the filter mask leaves them out). Each reads ``1 - distance / RANGE_MAX``: ``0.0`` where
        nothing is that close, towards ``1.0`` at a wall, so that open floor reads as no input at all
        (a tracker widened from one without readings then starts unperturbed there)."""
        x, y, yaw = (float(v) for v in pose)
        angles = yaw + 2.0 * np.pi * np.arange(count) / count
        start = (x, y, RANGE_HEIGHT)
        ends = [(x + RANGE_MAX * math.cos(a), y + RANGE_MAX * math.sin(a), RANGE_HEIGHT) for a in angles]
        hits = pb.rayTestBatch(
            [start] * count, ends, collisionFilterMask=_STATIC, physicsClientId=self.client
        )
        return np.array([1.0 - h[2] if h[0] >= 0 else 0.0 for h in hits], dtype=np.float32)

    @staticmethod
    def visible_in_cone(rho: np.ndarray, theta: np.ndarray, active: int) -> np.ndarray:
        """Which active players are inside the 90-degree cone and the 7 m range, occlusion ignored:
        the ``"cone"`` rule of :data:`~sb3_avt.envs.constants.VISIBILITY_RULES`; row 0 is False."""
        seen = (rho[:active] <= VIEW_RANGE) & (np.abs(theta[:active]) < HALF_FOV)
        seen[0] = False
        return seen

    def visible_in_image(self, mask: np.ndarray, rho: np.ndarray, active: int) -> np.ndarray:
        """Which active players the tracker's camera shows: within the 7 m range and covering at least
        :data:`~sb3_avt.envs.constants.VISIBLE_PIXEL_FRACTION` of its image, read from ``mask``, the
        body-id mask of ``render(tracker_pose, segmentation=True)``. The ``"pixels"`` rule of
        :data:`~sb3_avt.envs.constants.VISIBILITY_RULES`; row 0 (the tracker) is False."""
        ids = np.asarray(self.players[:active])
        counts = (mask.reshape(-1, 1) == ids.reshape(1, -1)).sum(axis=0)
        seen = (counts >= max(1, round(VISIBLE_PIXEL_FRACTION * mask.size))) & (rho[:active] <= VIEW_RANGE)
        seen[0] = False
        return seen

    @staticmethod
    def camera_position(pose: np.ndarray) -> tuple[float, float, float]:
        x, y, yaw = pose
        return (x + CAMERA_FORWARD * math.cos(yaw), y + CAMERA_FORWARD * math.sin(yaw), CAMERA_HEIGHT)

    def render(
        self, tracker_pose: np.ndarray, segmentation: bool = False
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """The tracker's first-person RGB image (uint8, HxWx3); with ``segmentation`` also the body-id mask."""
        eye = self.camera_position(tracker_pose)
        yaw = tracker_pose[2]
        look = (eye[0] + math.cos(yaw), eye[1] + math.sin(yaw), eye[2] - 0.08)
        view = pb.computeViewMatrix(eye, look, (0, 0, 1), physicsClientId=self.client)
        flags = 0 if segmentation else pb.ER_NO_SEGMENTATION_MASK
        n = self.image_size
        _, _, rgba, _, seg = pb.getCameraImage(
            n,
            n,
            view,
            self._projection,
            renderer=self._renderer,
            shadow=0,
            flags=flags,
            physicsClientId=self.client,
            **self.light,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(n, n, 4)[:, :, :3].copy()
        if segmentation:
            return rgb, np.asarray(seg, dtype=np.int32).reshape(n, n)
        return rgb

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if self.client is not None and self.client >= 0:
            with contextlib.suppress(pb.error):  # already gone: nothing left to release
                pb.disconnect(self.client)
            self.client = -1
