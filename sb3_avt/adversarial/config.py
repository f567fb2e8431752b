"""The config of the adversarial test (:class:`AdversarialConfig`, presets ``quick`` and ``paper``);
the test itself is :mod:`sb3_avt.adversarial.trainer`."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from sb3_avt.common.config_io import apply_overrides, build, load_preset
from sb3_avt.common.validate import require_positive_ints
from sb3_avt.envs.config import EnvConfig
from sb3_avt.envs.constants import MAX_DISTRACTORS, MAX_STEPS
from sb3_avt.envs.observations import TrackerView
from sb3_avt.selfplay.config import PPOConfig

#: The roles that learn against the frozen tracker.
ADVERSARIES = ("target", "distractor")


@dataclass(frozen=True)
class AdversarialConfig:
    """Settings of the adversarial test; ``AdversarialConfig.from_preset("paper")`` or ``"quick"``.

    Attributes:
        interactions: game steps of adversarial learning per seed, all phases together (the paper: 100K).
        seeds: one independent run per seed (the paper: 3).
        phase_interactions: game steps of one learning phase before the other adversary learns.
        order: the adversaries' learning order, repeated.
        num_distractors: distractors in every episode; 2 as the paper's Meta-2 setting (and this
            project's curriculum figure), so the adversaries are a target and a team of two.
        num_games: games run side by side.
        scene: the game's scene.
        max_steps: episode length limit.
        eval_every: learning interactions between two points of the curve (the first at 0).
        eval_episodes: the tracker's episodes per point of the curve (learning paused meanwhile).
        normalize_reward: a running reward normaliser per adversary role, as in self-play.
        target: RecurrentPPO settings of the target (the meta presets' values).
        distractor: RecurrentPPO settings of the distractors (the meta presets' values).
        threads: torch threads.
    """

    interactions: int = 100_000
    seeds: tuple[int, ...] = (0, 1, 2)
    phase_interactions: int = 10_000
    order: tuple[str, ...] = ADVERSARIES
    num_distractors: int = 2
    num_games: int = 8
    scene: str = "simple_room"
    max_steps: int = MAX_STEPS
    eval_every: int = 10_000
    eval_episodes: int = 16
    normalize_reward: bool = True
    target: PPOConfig = field(
        default_factory=lambda: PPOConfig(learning_rate=1e-3, n_steps=128, batch_size=128, ent_coef=0.03)
    )
    distractor: PPOConfig = field(
        default_factory=lambda: PPOConfig(learning_rate=1e-3, n_steps=64, batch_size=256, ent_coef=0.03)
    )
    threads: int = 1

    def __post_init__(self) -> None:
        positive = (
            "interactions",
            "phase_interactions",
            "num_games",
            "max_steps",
            "eval_every",
            "eval_episodes",
        )
        require_positive_ints(self, *positive, "threads")
        seeds = tuple(self.seeds)
        if (
            not seeds
            or len(set(seeds)) != len(seeds)
            or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in seeds)
        ):
            raise ValueError(f"seeds={list(seeds)} invalid; valid: distinct ints >= 0, at least one")
        object.__setattr__(self, "seeds", seeds)
        bad = [r for r in self.order if r not in ADVERSARIES]
        if bad or not self.order:
            raise ValueError(
                f"order={list(self.order)} invalid; valid: a non-empty list of {list(ADVERSARIES)}"
            )
        if not 0 <= self.num_distractors <= MAX_DISTRACTORS:
            raise ValueError(f"num_distractors={self.num_distractors!r} invalid; valid: 0..{MAX_DISTRACTORS}")
        if self.num_distractors == 0 and "distractor" in self.order:
            raise ValueError(
                "num_distractors=0 leaves no distractor to train: remove 'distractor' from order"
            )
        for role in ADVERSARIES:
            getattr(self, role).validate(role)
        self.env_config()  # validates the scene
        if self.eval_every > self.interactions:
            warnings.warn(
                f"eval_every={self.eval_every} exceeds interactions={self.interactions}: "
                "the curve has only its start and end points",
                stacklevel=2,
            )

    def env_config(self, view: TrackerView = TrackerView()) -> EnvConfig:
        """The game, with the tracker reading ``view`` (its image, or range readings for a meta
        tracker trained with them; the adversaries see the grounded state)."""
        return EnvConfig(
            scene=self.scene,
            num_distractors=self.num_distractors,
            max_steps=self.max_steps,
            **view.env_kwargs(),
        )

    @classmethod
    def from_preset(cls, preset: str, overrides: Sequence[str] = ()) -> AdversarialConfig:
        """A preset (``"quick"``, ``"paper"`` or a YAML path) with ``key.sub=value`` overrides."""
        data: dict[str, Any] = load_preset("sb3_avt.configs", "adversarial", preset)
        return build(cls, apply_overrides(data, list(overrides)))


__all__ = ["ADVERSARIES", "AdversarialConfig"]
