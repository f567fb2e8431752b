"""Scene layouts: the training room and the two unseen test scenes.

A scene is data: the walkable rectangle, axis-aligned box obstacles, the texture families of its
surfaces and players, and its default number of distractors. ``world.py`` turns it into bodies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sb3_avt.envs.constants import PLAYER_RADIUS


@dataclass(frozen=True)
class Box:
    """An axis-aligned obstacle: centre (x, y), half extents (hx, hy), height h, texture family."""

    x: float
    y: float
    hx: float
    hy: float
    h: float
    texture: str


@dataclass(frozen=True)
class SceneSpec:
    """Everything the world needs to build one scene.

    Attributes:
        name: scene id.
        half_x, half_y: the walkable area is ``[-half_x, half_x] x [-half_y, half_y]``, closed by walls.
        wall_height: height of the boundary walls.
        floor_texture, wall_texture: texture families of the floor and the boundary walls.
        player_texture: texture family the players' appearances are drawn from.
        distinct_appearances: how many different appearances the players of one episode may use
            (``1``: every player looks the same).
        obstacles: box obstacles inside the area.
        default_distractors: distractor count used when the caller gives none.
        augmentable: whether ``augment=True`` randomises textures and lights here.
    """

    name: str
    half_x: float
    half_y: float
    wall_height: float
    floor_texture: str
    wall_texture: str
    player_texture: str
    distinct_appearances: int
    obstacles: tuple[Box, ...]
    default_distractors: int
    augmentable: bool

    def is_free(self, xy: np.ndarray, clearance: float = PLAYER_RADIUS) -> bool:
        """Whether a disc of radius ``clearance`` at ``xy`` touches no wall or obstacle."""
        x, y = float(xy[0]), float(xy[1])
        if abs(x) > self.half_x - clearance or abs(y) > self.half_y - clearance:
            return False
        for b in self.obstacles:
            if abs(x - b.x) < b.hx + clearance and abs(y - b.y) < b.hy + clearance:
                return False
        return True

    def sample_free(
        self,
        rng: np.random.Generator,
        clearance: float = PLAYER_RADIUS,
        avoid: np.ndarray | None = None,
        avoid_radius: float = 0.0,
        max_tries: int = 1000,
    ) -> np.ndarray:
        """A uniform point of free space, at least ``avoid_radius`` from each row of ``avoid``."""
        for _ in range(max_tries):
            xy = rng.uniform((-self.half_x, -self.half_y), (self.half_x, self.half_y))
            if not self.is_free(xy, clearance):
                continue
            if avoid is not None and len(avoid) and np.min(np.linalg.norm(avoid - xy, axis=1)) < avoid_radius:
                continue
            return xy
        raise RuntimeError(f"scene {self.name!r}: no free point found in {max_tries} tries")


def _simple_room() -> SceneSpec:
    return SceneSpec(
        name="simple_room",
        half_x=5.0,
        half_y=5.0,
        wall_height=2.4,
        floor_texture="room_floor",
        wall_texture="room_wall",
        player_texture="room_player",
        distinct_appearances=8,
        obstacles=(),
        default_distractors=2,
        augmentable=True,
    )


def _urban() -> SceneSpec:
    # A street between building blocks, with kiosks, pillars and benches on the pavement.
    b, o = "urban_building", "urban_obstacle"
    obstacles = (
        Box(-9.0, 7.0, 3.0, 3.0, 6.0, b),
        Box(9.0, 7.0, 3.0, 3.0, 8.0, b),
        Box(-9.0, -7.0, 3.0, 3.0, 7.0, b),
        Box(9.0, -7.0, 3.0, 3.0, 5.0, b),
        Box(0.0, 0.0, 1.2, 1.2, 3.0, b),
        Box(-4.0, 3.5, 0.3, 0.3, 2.5, o),
        Box(4.0, -3.5, 0.3, 0.3, 2.5, o),
        Box(-3.5, -5.0, 1.0, 0.4, 1.0, o),
        Box(3.5, 5.0, 1.0, 0.4, 1.0, o),
        Box(6.5, 0.5, 0.5, 0.5, 1.6, o),
        Box(-6.5, -0.5, 0.5, 0.5, 1.6, o),
    )
    return SceneSpec(
        name="urban",
        half_x=12.0,
        half_y=10.0,
        wall_height=4.0,
        floor_texture="urban_ground",
        wall_texture="urban_building",
        player_texture="urban_player",
        distinct_appearances=4,
        obstacles=obstacles,
        default_distractors=4,
        augmentable=False,
    )


def _parking() -> SceneSpec:
    # Two rows of parked cars (4.4 m x 1.8 m x 1.5 m) with driving lanes between them.
    cars = []
    for row_y in (-4.0, 4.0):
        for k, x in enumerate(np.arange(-7.5, 8.0, 3.0)):
            if (k + int(row_y > 0)) % 3 == 2:
                continue  # an empty bay now and then
            cars.append(Box(float(x), row_y, 0.9, 2.2, 1.5, "parking_car"))
    return SceneSpec(
        name="parking",
        half_x=10.0,
        half_y=8.0,
        wall_height=3.0,
        floor_texture="parking_ground",
        wall_texture="parking_wall",
        player_texture="parking_player",
        distinct_appearances=1,
        obstacles=tuple(cars),
        default_distractors=2,
        augmentable=False,
    )


SCENES: dict[str, SceneSpec] = {s.name: s for s in (_simple_room(), _urban(), _parking())}


def get_scene(name: str) -> SceneSpec:
    """The scene of that name, or a ``ValueError`` that lists the valid ones."""
    if name not in SCENES:
        raise ValueError(f"unknown scene {name!r}; valid scenes: {sorted(SCENES)}")
    return SCENES[name]
