"""Typed, validated configuration of the tracking game."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from sb3_avt.envs.constants import (
    COLLISION_PENALTY,
    COLLISION_RULES,
    MAX_DISTRACTORS,
    MAX_OCCUPANCY_CELLS,
    MAX_RANDOM_OBSTACLES,
    MAX_RANGE_READINGS,
    MAX_STEPS,
    MIN_IMAGE_SIZE,
    MIN_OCCUPANCY_CELLS,
    OCCUPANCY_SIDE,
    VISIBILITY_RULES,
)
from sb3_avt.envs.scenes import get_scene

OBSERVATIONS = ("state", "image", "both")
SCRIPTABLE_ROLES = ("target", "distractor")
RENDERERS = ("auto", "tiny", "egl")
#: Where ``augment=True`` draws its looks from (see :meth:`sb3_avt.envs.world.World.set_appearance`).
AUGMENT_LOOKS = ("scene", "wide")
MAX_IMAGE_SIZE = 512


@dataclass(frozen=True)
class EnvConfig:
    """Arguments of :func:`sb3_avt.envs.parallel_env`; ``validate`` runs at construction.

    Attributes:
        scene: ``"simple_room"`` (training), ``"urban"`` or ``"parking"`` (unseen test scenes).
        num_distractors: an int, or an inclusive ``(low, high)`` range drawn per episode, within
            ``0..4``; ``None`` takes the scene's default (room 2, urban 4, parking 2).
        observation: the tracker's observation, ``"state"`` (grounded), ``"image"`` (first-person
            RGB) or ``"both"``; target and distractors always observe the grounded state.
        image_size: side of the square image, ``32..512`` (the paper uses 120).
        augment: randomise textures of floor, walls and players and the light every episode
            (training room only; the test scenes keep their own looks).
        augment_looks: what ``augment`` draws from: ``"scene"`` (the default, the looks every pool
            and student here before it was trained with: the room's own 6 floors, 6 walls and 8
            player textures, players drawn with replacement) or ``"wide"`` (the ``wide_*`` texture
            families: 32 floors, 32 walls, 64 players of every pattern, each with a random palette;
            each episode picks 1 to 8 of the player looks and every player wears one of those, so
            anything from all-identical players, as in Parking Lot, to all-different happens).
            No effect without ``augment``.
        max_steps: episode length limit (500 in the paper).
        scripted: roles driven by the built-in navigator instead of by actions (``"target"``,
            ``"distractor"``); scripted agents are in the world but not in ``env.agents``.
        renderer: ``"tiny"`` (CPU), ``"egl"`` (GPU) or ``"auto"`` (EGL when a GPU is present).
        visibility: what "in view" means for the lost rule, SR, Freq and the failure split:
            ``"rays"`` (the default, the rule every pool here was trained with), ``"pixels"`` (what
            the rendered image shows) or ``"cone"`` (cone and range only, as the SPEC and the
            reference define it; see :data:`~sb3_avt.envs.constants.VISIBILITY_RULES`). Spawning
            always uses the rays, so every rule starts from the same layouts.
        collision: which contacts cost the collision penalty: ``"contact"`` (the default, the rule
            every pool here was trained with: any contact, walls and obstacles included) or
            ``"players"`` (another player's body only, as in the reference environment); a contact
            blocks the move either way (see :data:`~sb3_avt.envs.constants.COLLISION_RULES`).
        player_contact_penalty: what a step in contact with another player's body costs each
            player in it (``COLLISION_PENALTY``, -1, by default, the rule every pool here was
            trained with; a wall or obstacle contact keeps costing ``COLLISION_PENALTY`` under the
            ``"contact"`` rule). A training switch (issue 14: a larger cost gives a tracker a reason
            to give way to the players it sees); every evaluation uses the default.
        range_readings: ``0`` (the default, the grounded state every pool here was trained with) or
            the number of range readings of walls and obstacles around the tracker, ``1..32``, added
            to the tracker's grounded state as ``ranges`` (see
            :data:`~sb3_avt.envs.constants.RANGE_MAX`); target and distractors never get them.
        tracker_motion: ``False`` (the default, the grounded state every pool here was trained with)
            or ``True``: the tracker's grounded state also holds ``motion``, its own smoothed
            velocity and whether its last move was blocked by a contact (issue 14: a body that
            touches another keeps its place, and without this the tracker cannot tell that it is
            pushing against a walker behind it); target and distractors never get it.
        random_obstacles: ``0`` (the default: the scene as it is) or ``1..8`` boxes of random size,
            place and wall texture added to the scene every episode (the room's own wall looks, or
            with ``augment`` the looks it draws from); they block, hide and collide like the scene's
            own obstacles, and spawns and the navigator's goals avoid them
            (:meth:`sb3_avt.envs.world.World.place_random_obstacles`). An inclusive ``(low, high)``
            range within ``0..8`` draws the count per episode (issue 39); a fixed count draws none,
            so every seed's episodes stay as they were.
        occupancy_grid: ``0`` (the default, the grounded state every pool here was trained with) or
            ``N`` in ``3..32``: the tracker's grounded state also holds ``occupancy``, an ``N x N``
            grid of how much of each cell walls and obstacles cover, over a square of
            ``OCCUPANCY_SIDE`` (6) m centred on the tracker in its own frame (issue 39; see
            :func:`sb3_avt.envs.occupancy.egocentric_grid`); target and distractors never get it.
        target_memory: ``False`` (the default) or ``True``: the tracker's grounded state also holds
            ``target_memory``, where it last saw the target (in its current frame) and how long ago
            (issue 39: the poses say where the target is, not whether the tracker can see it).
    """

    scene: str = "simple_room"
    num_distractors: int | tuple[int, int] | None = None
    observation: str = "state"
    image_size: int = 120
    augment: bool = False
    augment_looks: str = "scene"
    max_steps: int = MAX_STEPS
    scripted: tuple[str, ...] = field(default_factory=tuple)
    renderer: str = "auto"
    visibility: str = "rays"
    collision: str = "contact"
    player_contact_penalty: float = COLLISION_PENALTY
    range_readings: int = 0
    tracker_motion: bool = False
    random_obstacles: int | tuple[int, int] = 0
    occupancy_grid: int = 0
    target_memory: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.scripted, str | bytes):  # tuple("target") would be its letters
            raise ValueError(
                f"scripted={self.scripted!r} invalid; valid: a tuple of roles from {list(SCRIPTABLE_ROLES)}, "
                f"e.g. ({self.scripted!r},)"
            )
        object.__setattr__(self, "scripted", tuple(self.scripted))
        if isinstance(self.num_distractors, list):
            object.__setattr__(self, "num_distractors", tuple(self.num_distractors))
        if isinstance(self.random_obstacles, list):
            object.__setattr__(self, "random_obstacles", tuple(self.random_obstacles))
        self.validate()

    def validate(self) -> None:
        """Raise ``ValueError`` naming the bad value and the valid ones."""
        scene = get_scene(self.scene)
        low, high = self.distractor_range
        if not (0 <= low <= high <= MAX_DISTRACTORS):
            raise ValueError(
                f"num_distractors={self.num_distractors!r} out of range; valid: an int or a (low, high) "
                f"range within 0..{MAX_DISTRACTORS}"
            )
        if self.observation not in OBSERVATIONS:
            raise ValueError(f"unknown observation {self.observation!r}; valid: {list(OBSERVATIONS)}")
        if (
            not isinstance(self.image_size, int)
            or isinstance(self.image_size, bool)
            or not MIN_IMAGE_SIZE <= self.image_size <= MAX_IMAGE_SIZE
        ):
            raise ValueError(
                f"image_size={self.image_size!r} invalid; valid: an int in {MIN_IMAGE_SIZE}..{MAX_IMAGE_SIZE}"
            )
        if not isinstance(self.max_steps, int) or isinstance(self.max_steps, bool) or self.max_steps < 1:
            raise ValueError(f"max_steps={self.max_steps!r} invalid; valid: a positive int")
        bad = [r for r in self.scripted if r not in SCRIPTABLE_ROLES]
        if bad:
            raise ValueError(f"scripted roles {bad} unknown; valid: {list(SCRIPTABLE_ROLES)}")
        if self.renderer not in RENDERERS:
            raise ValueError(f"unknown renderer {self.renderer!r}; valid: {list(RENDERERS)}")
        if self.visibility not in VISIBILITY_RULES:
            raise ValueError(f"unknown visibility rule {self.visibility!r}; valid: {list(VISIBILITY_RULES)}")
        if self.collision not in COLLISION_RULES:
            raise ValueError(f"unknown collision rule {self.collision!r}; valid: {list(COLLISION_RULES)}")
        pen = self.player_contact_penalty
        if isinstance(pen, bool) or not isinstance(pen, int | float) or not -100.0 <= pen <= 0.0:
            raise ValueError(f"player_contact_penalty={pen!r} invalid; valid: a number in -100..0")
        r = self.range_readings
        if isinstance(r, bool) or not isinstance(r, int) or not 0 <= r <= MAX_RANGE_READINGS:
            raise ValueError(f"range_readings={r!r} invalid; valid: an int in 0..{MAX_RANGE_READINGS}")
        if r and self.observation == "image":
            raise ValueError(
                f"range_readings={r} needs the grounded state; valid with observation 'state' or 'both', "
                "not 'image'"
            )
        if not isinstance(self.tracker_motion, bool):
            raise ValueError(f"tracker_motion={self.tracker_motion!r} invalid; valid: True or False")
        if self.tracker_motion and self.observation == "image":
            raise ValueError(
                "tracker_motion=True needs the grounded state; valid with observation 'state' or 'both', "
                "not 'image'"
            )
        self.obstacle_range  # noqa: B018 - validates random_obstacles
        g = self.occupancy_grid
        if (
            isinstance(g, bool)
            or not isinstance(g, int)
            or not (g == 0 or MIN_OCCUPANCY_CELLS <= g <= MAX_OCCUPANCY_CELLS)
        ):
            raise ValueError(
                f"occupancy_grid={g!r} invalid; valid: 0 (none) or an int in "
                f"{MIN_OCCUPANCY_CELLS}..{MAX_OCCUPANCY_CELLS} (cells a side over {OCCUPANCY_SIDE} m)"
            )
        if not isinstance(self.target_memory, bool):
            raise ValueError(f"target_memory={self.target_memory!r} invalid; valid: True or False")
        for name, on in (("occupancy_grid", g), ("target_memory", self.target_memory)):
            if on and self.observation == "image":
                raise ValueError(
                    f"{name}={on!r} needs the grounded state; valid with observation 'state' or 'both', "
                    "not 'image'"
                )
        if not isinstance(self.augment, bool):
            raise ValueError(f"augment={self.augment!r} invalid; valid: True or False")
        if self.augment_looks not in AUGMENT_LOOKS:
            raise ValueError(f"augment_looks={self.augment_looks!r} invalid; valid: {list(AUGMENT_LOOKS)}")
        del scene

    @classmethod
    def of(cls, section: Any, **fixed: Any) -> EnvConfig:
        """The world a stage config's game section describes: its fields (each named as an
        ``EnvConfig`` field, e.g. ``scene``, ``num_distractors``) with the stage's ``fixed`` values
        (e.g. ``observation="state"``). A field ``EnvConfig`` lacks is a ``TypeError`` here, so a
        section cannot drop one of its fields on the way to the env."""
        values = {f.name: getattr(section, f.name) for f in dataclasses.fields(section)}
        return cls(**values, **fixed)

    @property
    def obstacle_range(self) -> tuple[int, int]:
        """Inclusive ``(low, high)`` of the per-episode count of random obstacles.

        Raises:
            ValueError: a count or range outside ``0..MAX_RANDOM_OBSTACLES``.
        """
        k = self.random_obstacles
        valid = f"valid: an int or a (low, high) range within 0..{MAX_RANDOM_OBSTACLES}"
        if isinstance(k, int) and not isinstance(k, bool):
            low = high = k
        elif (
            isinstance(k, tuple)
            and len(k) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) for v in k)
        ):
            low, high = k
        else:
            raise ValueError(f"random_obstacles={k!r} invalid; {valid}")
        if not 0 <= low <= high <= MAX_RANDOM_OBSTACLES:
            raise ValueError(f"random_obstacles={k!r} invalid; {valid}")
        return low, high

    @property
    def distractor_range(self) -> tuple[int, int]:
        """Inclusive ``(low, high)`` of the per-episode distractor count."""
        n = self.num_distractors
        if n is None:
            d = get_scene(self.scene).default_distractors
            return d, d
        if isinstance(n, bool):
            raise ValueError(
                f"num_distractors={n!r} invalid; valid: an int or a (low, high) range within 0..4"
            )
        if isinstance(n, int):
            return n, n
        if (
            isinstance(n, tuple)
            and len(n) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) for v in n)
        ):
            return n[0], n[1]
        raise ValueError(
            f"num_distractors={n!r} invalid; valid: an int or a (low, high) range within 0..{MAX_DISTRACTORS}"
        )
