"""The config of the end-to-end visual RL baselines and the "w/o teacher-student" ablation
(:class:`VisualRLConfig`, presets ``quick``, ``cpu`` and ``paper``); the trainer is
:mod:`sb3_avt.baselines.visual_rl`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sb3_avt.common.config_io import apply_overrides, build, load_preset
from sb3_avt.common.validate import require_positive_ints
from sb3_avt.envs.config import EnvConfig
from sb3_avt.envs.constants import MAX_DISTRACTORS
from sb3_avt.policies.visual import VALID_IMAGE_SIZES
from sb3_avt.policies.visual_config import VisualNetConfig
from sb3_avt.pool.zoo import STRATEGIES
from sb3_avt.selfplay.config import PPOConfig

#: The methods, and the folder names of their run and output pool.
METHODS: dict[str, str] = {
    "sarl": "sarl",
    "sarl+": "sarl_plus",
    "advat": "advat",
    "advat+": "advat_plus",
    "no_teacher": "no_teacher",
}
#: The paper's names (the ablation's as :data:`sb3_avt.evaluation.paper.METHODS` aliases it).
PAPER_NAMES: dict[str, str] = {
    "sarl": "SARL",
    "sarl+": "SARL+",
    "advat": "AD-VAT",
    "advat+": "AD-VAT+",
    "no_teacher": "w/o teacher-student learning",
}
_SCRIPTED: dict[str, tuple[str, ...]] = {
    "sarl": ("target",),
    "sarl+": ("target", "distractor"),
    "advat": (),
    "advat+": ("distractor",),
    "no_teacher": (),
}
DEVICES = ("auto", "cpu", "cuda")


@dataclass(frozen=True)
class VisualRLConfig:
    """One visual RL run; ``VisualRLConfig.from_preset("quick")`` or ``"paper"``.

    Attributes:
        method: ``"sarl"``, ``"sarl+"``, ``"advat"``, ``"advat+"`` or ``"no_teacher"`` (module docstring).
        seed: seeds the games, the networks and the pool draws.
        interactions: the tracker's learning game steps (the SPEC: 2M).
        num_games: games run side by side (one tracker each).
        image_size: side of the tracker's image, 115..122 for the network (the paper: 120).
        augment: random illumination and textures every episode (the augmented training room).
        scene: the training scene.
        max_steps: episode length limit.
        num_distractors: distractors of the ``+`` methods and of ``no_teacher`` (the others have none).
        renderer: ``"auto"``, ``"tiny"`` (CPU) or ``"egl"`` (GPU).
        attention: keep the recurrent attention branch; ``None``: off for SARL / AD-VAT, on for
            ``no_teacher``.
        network: the sizes of the tracker's recurrent core (the student's ``student.*`` keys, so a
            baseline can have the same network as the student; the defaults are the paper's).
        wall_seconds: also stop the tracker's learning once the run has used this much wall clock,
            summed over its attempts (``null``: ``interactions`` alone); for comparisons at equal
            compute. ``state.json`` and the pool entry record the wall and CPU seconds used.
        cpu_seconds: the same for this process's CPU time (``time.process_time``, all threads). With
            both, the run stops once it has used both: at least the wall clock and at least the CPU
            time of the run it is compared with, so a run that shares the machine with other work
            takes longer but still gets its CPU (issue 18).
        phase_interactions: AD-VAT: tracker game steps per phase.
        target_phase_interactions: AD-VAT: target game steps per phase.
        checkpoint_every: game steps (all phases) between checkpoints.
        normalize_reward: a running reward normaliser per learning role.
        zoo: ``no_teacher``: the pool whose target-distractor teams are drawn every episode.
        strategy: ``no_teacher``: how teams are drawn (``"uniform"``: the whole curriculum).
        pools_root: parent folder of the output pools; the tracker goes to :attr:`out_zoo`,
            ``<pools_root>/<method>``.
        runs_root: parent folder of the run folders; the run is :attr:`run_dir`, ``<runs_root>/<method>``.
            (``run_dir`` and ``out_zoo`` name the run folder and the output pool in every stage; a
            baseline's are derived from its method, so that the seven methods never share one.)
        device: the tracker's device (``"auto"``: CUDA when present); AD-VAT's target stays on CPU.
        tracker: RecurrentPPO settings of the visual tracker (``n_steps`` per game).
        target: RecurrentPPO settings of AD-VAT's target.
        threads: torch threads.
        wandb: ``"offline"`` (the default), ``"online"`` or ``"disabled"``.
    """

    method: str = "sarl"
    seed: int = 0
    interactions: int = 2_000_000
    num_games: int = 8
    image_size: int = 120
    augment: bool = True
    scene: str = "simple_room"
    max_steps: int = 500
    num_distractors: int = 2
    renderer: str = "auto"
    attention: bool | None = None
    network: VisualNetConfig = field(default_factory=VisualNetConfig)
    wall_seconds: float | None = None
    cpu_seconds: float | None = None
    phase_interactions: int = 50_000
    target_phase_interactions: int = 50_000
    checkpoint_every: int = 50_000
    normalize_reward: bool = True
    zoo: str = "zoo/meta"
    strategy: str = "uniform"
    pools_root: str = "zoo/baselines"
    runs_root: str = "runs/baselines"
    device: str = "auto"
    tracker: PPOConfig = field(
        default_factory=lambda: PPOConfig(learning_rate=1e-3, gamma=0.9, ent_coef=0.01)
    )
    target: PPOConfig = field(default_factory=lambda: PPOConfig(learning_rate=1e-3, gamma=0.9, ent_coef=0.03))
    threads: int = 1
    wandb: str = "offline"

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method={self.method!r} unknown; valid: {list(METHODS)}")
        if self.image_size not in VALID_IMAGE_SIZES:
            raise ValueError(
                f"image_size={self.image_size!r}: the visual network takes image sides "
                f"{VALID_IMAGE_SIZES[0]}..{VALID_IMAGE_SIZES[-1]} (the paper uses 120)"
            )
        require_positive_ints(
            self,
            "interactions",
            "num_games",
            "phase_interactions",
            "target_phase_interactions",
            "checkpoint_every",
            "threads",
        )
        if not 0 <= self.num_distractors <= MAX_DISTRACTORS:
            raise ValueError(f"num_distractors={self.num_distractors!r} invalid; valid: 0..{MAX_DISTRACTORS}")
        if self.strategy not in STRATEGIES:
            raise ValueError(f"strategy={self.strategy!r} unknown; valid: {list(STRATEGIES)}")
        if self.device not in DEVICES:
            raise ValueError(f"device={self.device!r} invalid; valid: {list(DEVICES)}")
        if self.wandb not in ("offline", "online", "disabled"):
            raise ValueError(f"wandb={self.wandb!r} invalid; valid: 'offline', 'online', 'disabled'")
        for name in ("wall_seconds", "cpu_seconds"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int | float) or not v > 0):
                raise ValueError(f"{name}={v!r} invalid; valid: a positive number or null")
        self.network.validate("network")
        self.tracker.validate("tracker")
        self.target.validate("target")
        self.env_config()  # validates scene, max_steps, renderer

    @property
    def adversarial(self) -> bool:
        """Whether a target learns (AD-VAT)."""
        return self.method in ("advat", "advat+")

    @property
    def use_attention(self) -> bool:
        """The attention switch: ``attention`` if given, else on for ``no_teacher`` only."""
        return self.method == "no_teacher" if self.attention is None else self.attention

    @property
    def slug(self) -> str:
        """The method's folder name (``"sarl_plus"`` for ``"sarl+"``)."""
        return METHODS[self.method]

    @property
    def run_dir(self) -> Path:
        """This run's folder: ``<runs_root>/<method>``."""
        return Path(self.runs_root) / self.slug

    @property
    def out_zoo(self) -> Path:
        """The pool the final tracker goes to: ``<pools_root>/<method>``."""
        return Path(self.pools_root) / self.slug

    def env_config(self) -> EnvConfig:
        """The game: the tracker sees images, the scripted roles of the method follow the navigator."""
        plus = self.method in ("sarl+", "advat+", "no_teacher")
        return EnvConfig(
            scene=self.scene,
            num_distractors=self.num_distractors if plus else 0,
            observation="image",
            image_size=self.image_size,
            augment=self.augment,
            max_steps=self.max_steps,
            scripted=_SCRIPTED[self.method],
            renderer=self.renderer,
        )

    @classmethod
    def from_preset(cls, preset: str, overrides: Sequence[str] = ()) -> VisualRLConfig:
        """A preset (``"quick"``, ``"paper"`` or a YAML path) with ``key.sub=value`` overrides."""
        data: dict[str, Any] = load_preset("sb3_avt.configs", "visual_rl", preset)
        return build(cls, apply_overrides(data, list(overrides)))
