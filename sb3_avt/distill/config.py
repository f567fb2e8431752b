"""Configuration of the distillation stage (SPEC section 5): DAgger from the meta tracker to the student."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from sb3_avt.common.config_io import apply_overrides, build, load_preset
from sb3_avt.common.validate import require_apart, require_folder, require_positive_ints
from sb3_avt.distill.beta import BetaSchedule, make_beta
from sb3_avt.envs.config import EnvConfig
from sb3_avt.measure.runner import Setting
from sb3_avt.policies.visual import VALID_IMAGE_SIZES
from sb3_avt.policies.visual_config import VisualNetConfig
from sb3_avt.pool.zoo import STRATEGIES

DEVICES = ("auto", "cpu", "cuda")
BACKENDS = ("local", "ray")


@dataclass(frozen=True)
class DistillGameConfig:
    """The game the student plays: the augmented training room with the image and the grounded state.

    Attributes:
        scene: the training scene (the SPEC: the simple room).
        num_distractors: fixed at 2 in this stage (SPEC section 5); a ``(low, high)`` range is allowed.
        image_size: side of the tracker's image (the paper: 120); the student adapts to any side in
            ``VALID_IMAGE_SIZES`` (its CNN map is ``cnn_output_side(image_size)`` wide).
        augment: random illumination and textures every episode (SPEC section 5).
        augment_looks: what ``augment`` draws from, ``"scene"`` (the room's own textures) or
            ``"wide"`` (random-palette families of every pattern; see ``EnvConfig.augment_looks``).
        random_obstacles: boxes of random size, place and wall texture added to the room every
            episode (``0``: none; see ``EnvConfig.random_obstacles``).
        max_steps: episode length limit (the SPEC: 500).
        renderer: ``"auto"``, ``"tiny"`` (CPU) or ``"egl"`` (GPU).
        scripted: roles driven by the scripted navigator instead of pool snapshots; ``[target,
            distractor]`` is the paper's "w/o multi-agent curriculum" ablation (the teacher still
            labels every step).
    """

    scene: str = "simple_room"
    num_distractors: int | tuple[int, int] = 2
    image_size: int = 120
    augment: bool = True
    augment_looks: str = "scene"
    random_obstacles: int = 0
    max_steps: int = 500
    renderer: str = "auto"
    scripted: tuple[str, ...] = ()

    def env_config(self) -> EnvConfig:
        return EnvConfig.of(replace(self, scripted=tuple(self.scripted)), observation="both")


@dataclass(frozen=True)
class BetaConfig:
    """DAgger's mixing schedule: the executed action is the teacher's with probability beta.

    Attributes:
        kind: ``"constant"`` (``start``), ``"linear"`` (``start`` to ``end`` over ``steps``) or
            ``"exponential"`` (``start * decay ** (step / steps)``, floored at ``end``).
        start, end, steps, decay: see ``kind``; ``steps`` counts collected env steps.
        hold: collected env steps at ``start`` before the schedule begins (behaviour cloning
            first: ``start=1`` with a hold has the teacher drive, and while beta is exactly 1 the
            samplers skip the student's forward pass).
    """

    kind: str = "constant"
    start: float = 0.0
    end: float = 0.0
    steps: int = 100_000
    decay: float = 0.5
    hold: int = 0


@dataclass(frozen=True)
class SamplerConfig:
    """The samplers: processes that run the student in games and collect teacher-labelled episodes.

    Attributes:
        num_samplers: sampler processes (the SPEC: 4); 0 runs one sampler inside the learner's process.
        games_per_sampler: games each sampler steps side by side (batched student inference).
        navigator_games: how many of each sampler's games (the last ones) have the target and the
            distractors driven by the scripted navigator (the Nav-x walkers) instead of a pool team;
            0 (the paper) to ``games_per_sampler``. The teacher labels every step either way.
        navigator_from: collected steps before the navigator games join (until then every game
            plays pool teams): a curriculum, since a student that has not yet learned where the
            target is in the image does not start learning on the navigator's games (issue 12).
        strategy: how target-distractor teams are drawn from the pool each episode.
        device: where the samplers run the student and the teacher (``"cpu"`` or ``"cuda"``).
        publish_every: learner updates between two publications of the student's parameters.
        queue_size: finished episodes the queue to the learner holds before samplers block.
        threads: torch threads per sampler process.
        beta: the mixing schedule (the SPEC: the student's action is executed, beta 0).
        backend: ``"local"`` (processes on this machine) or ``"ray"`` (Ray actors, see
            :mod:`sb3_avt.distill.ray_workers`; ``pip install 'sb3_avt[ray]'``).
        ray_address: the Ray cluster to join (``None``: Ray's ``RAY_ADDRESS``, else a local instance).
    """

    num_samplers: int = 4
    games_per_sampler: int = 1
    navigator_games: int = 0
    navigator_from: int = 0
    strategy: str = "uniform"
    device: str = "cpu"
    publish_every: int = 20
    queue_size: int = 8
    threads: int = 1
    beta: BetaConfig = field(default_factory=BetaConfig)
    backend: str = "local"
    ray_address: str | None = None


@dataclass(frozen=True)
class CurriculumPhase:
    """One phase of the distillation's curriculum: from ``start`` collected steps on, the samplers
    play these games (``None``: the stage's own value, ``game.*`` / ``sampler.*``).

    Attributes:
        start: collected env steps at which the phase begins (the samplers are rebuilt then; the
            buffer keeps the earlier episodes).
        navigator_games: games per sampler (the last ones) played by the scripted navigator's
            target and look-alikes instead of a pool team.
        num_distractors: distractors in every game of the phase, an int or a ``(low, high)`` range.
        augment: random textures and light every episode.
        random_obstacles: boxes of random size and place added to the room every episode (``0``:
            none; ``game.random_obstacles``).
    """

    start: int = 0
    navigator_games: int | None = None
    num_distractors: int | tuple[int, int] | None = None
    augment: bool | None = None
    random_obstacles: int | None = None


@dataclass(frozen=True)
class LearnerConfig:
    """The learner: truncated BPTT over buffer windows, loss KL(teacher || student).

    Attributes:
        learning_rate: Adam's step size (the SPEC: 1e-4).
        adam_eps: Adam's epsilon (SB3's default 1e-5; with ConvLSTM gradients of about 1e-7 per
            element it caps their steps at about 1 % of the learning rate, so the ``cpu`` preset uses 1e-8).
        batch_size: windows per batch (the SPEC: 8 sequences).
        window: steps per window, the truncated-BPTT length (the SPEC: 20-30).
        buffer_episodes: episodes the buffer keeps, newest replacing oldest (the SPEC: 500).
        learning_starts: episodes in the buffer before the first update.
        min_updates_per_step, max_updates_per_step: bounds on learner updates per collected env
            step (``max * batch_size * window`` is the replay ratio); see :mod:`sb3_avt.distill.trainer`.
        flip_prob: fraction of windows flipped left-right (images and teacher labels).
        flip_burn_in: loss steps masked at the start of a flipped window that starts mid-episode
            (it starts from a zero state, see :mod:`sb3_avt.distill.learner`).
        max_grad_norm: gradient-norm clip (0: none; not in the SPEC, a safety net).
        device: ``"auto"`` (CUDA when present), ``"cpu"`` or ``"cuda"``.
        compress_level: zlib level of the stored frames (1: fast, lossless).
        refresh_every: learner updates between two recomputations of every buffered episode's
            stored window-start states by the current student (0: never; the states then stay
            those the sampler's student had, and teacher-driven episodes collected without the
            student's forward pass keep zero states).
        labels: the samplers store every frame's per-pixel class map (:mod:`sb3_avt.envs.labels`)
            beside it; training data only (needed by the two options below and by ``paste_prob``).
        perception_weight: weight of the dense perception loss (a target map and a distractor map
            read from the ConvLSTM attention state, BCE against the downsampled labels; see
            :mod:`sb3_avt.distill.perception`) added to the KL. ``0``: the paper's student, exactly
            the KL and the student's own parameters.
        perception_dice: weight of a soft Dice term beside the BCE inside the perception loss.
        color_jitter: strength ``s`` of a per-window colour jitter of the student's images (channel
            gains and brightness in ``1 +- s``, contrast; 0: off); the teacher's labels are unchanged.
        random_conv_prob: probability that a window's images go through a random 3x3 convolution.
        paste_prob: probability that a window's background and static pixels get a random texture
            (through its label maps; target and distractors untouched).
    """

    learning_rate: float = 1e-4
    adam_eps: float = 1e-5
    batch_size: int = 8
    window: int = 25
    buffer_episodes: int = 500
    learning_starts: int = 4
    min_updates_per_step: float = 0.005
    max_updates_per_step: float = 0.02
    flip_prob: float = 0.5
    flip_burn_in: int = 0
    max_grad_norm: float = 10.0
    device: str = "auto"
    compress_level: int = 1
    refresh_every: int = 0
    labels: bool = False
    perception_weight: float = 0.0
    perception_dice: float = 0.0
    color_jitter: float = 0.0
    random_conv_prob: float = 0.0
    paste_prob: float = 0.0


@dataclass(frozen=True)
class StudentConfig(VisualNetConfig):
    """The student network (:class:`~sb3_avt.policies.visual.VisualTrackerPolicy`); defaults: the paper's.

    The sizes are :class:`~sb3_avt.policies.visual_config.VisualNetConfig`'s (the visual RL
    baselines take the same ones, as ``network``).

    Attributes:
        attention: keep the ConvLSTM recurrent attention branch (False: the ablation).
    """

    attention: bool = True


@dataclass(frozen=True)
class DistillConfig:
    """Everything the distillation stage needs; ``DistillConfig.from_preset("quick")`` or ``"paper"``.

    Attributes:
        seed: seeds games, pool draws, samplers and the learner.
        zoo: the pool of stage 1: teacher (its meta tracker) and target-distractor teams; the final
            student is added to it as role ``"tracker"`` with ``metrics["student"] = True``, unless
            ``out_zoo`` names another pool.
        out_zoo: the pool the final student goes to (created if missing); ``None``: ``zoo``. An
            ablation's student can go to a pool of its own and leave the shipped pool as it is.
        teacher_step: the pool step of the teacher; ``None``: the fine-tuned meta tracker.
        init_student: the pool step of a student in ``zoo`` whose parameters the run starts from
            (its network must have this config's shape); the optimizer and the buffer start empty,
            and ``total_steps`` and the phases count this run's steps. ``None``: a fresh student.
        run_dir: checkpoints, resolved config, tensorboard and wandb files.
        total_steps: env steps to collect (the SPEC: 2M).
        checkpoint_every: env steps between checkpoints.
        eval_every: env steps between evaluations (0: none); ``eval_setting`` for ``eval_episodes``.
        log_every: learner updates between two log lines.
        threads: torch threads of the learner process.
        wandb: ``"offline"`` (the default), ``"online"`` or ``"disabled"``.
        curriculum: phases by collected steps that change the samplers' games (navigator games,
            distractors, augmentation), in increasing ``start``; empty: the same games throughout.
    """

    seed: int = 0
    zoo: str = "zoo/meta"
    out_zoo: str | None = None
    teacher_step: int | None = None
    init_student: int | None = None
    run_dir: str = "runs/distill"
    total_steps: int = 2_000_000
    checkpoint_every: int = 50_000
    eval_every: int = 0
    eval_setting: str = "nav-2"
    eval_episodes: int = 10
    log_every: int = 10
    threads: int = 1
    wandb: str = "offline"
    game: DistillGameConfig = field(default_factory=DistillGameConfig)
    student: StudentConfig = field(default_factory=StudentConfig)
    sampler: SamplerConfig = field(default_factory=SamplerConfig)
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    curriculum: tuple[CurriculumPhase, ...] = ()

    def __post_init__(self) -> None:
        require_folder(self.zoo, "zoo")
        written = ("out_zoo", self.out_zoo) if self.out_zoo is not None else ("zoo", self.zoo)
        require_apart(written[1], self.run_dir, (written[0], "run_dir"))
        game = self.game
        if game.image_size not in VALID_IMAGE_SIZES:
            raise ValueError(
                f"game.image_size={game.image_size!r}: the student's network takes image sides "
                f"{VALID_IMAGE_SIZES[0]}..{VALID_IMAGE_SIZES[-1]} (the paper uses 120)"
            )
        self.student.validate("student")
        game.env_config()  # validates scene, distractors, max_steps, renderer
        require_positive_ints(
            self, "total_steps", "checkpoint_every", "log_every", "threads", "eval_episodes"
        )
        require_positive_ints(
            self.sampler, "games_per_sampler", "publish_every", "queue_size", "threads", where="sampler"
        )
        require_positive_ints(self.learner, "batch_size", "window", "buffer_episodes", where="learner")
        if self.eval_every < 0 or self.sampler.num_samplers < 0 or self.learner.learning_starts < 0:
            raise ValueError("eval_every, sampler.num_samplers and learner.learning_starts must be >= 0")
        if not 0 <= self.sampler.navigator_games <= self.sampler.games_per_sampler:
            raise ValueError(
                f"sampler.navigator_games={self.sampler.navigator_games!r} invalid; valid: 0 to "
                f"sampler.games_per_sampler={self.sampler.games_per_sampler}"
            )
        if self.sampler.navigator_from < 0:
            raise ValueError(f"sampler.navigator_from={self.sampler.navigator_from!r} invalid; valid: >= 0")
        if self.sampler.backend not in BACKENDS:
            raise ValueError(f"sampler.backend={self.sampler.backend!r} invalid; valid: {list(BACKENDS)}")
        if self.sampler.backend == "ray" and self.sampler.num_samplers < 1:
            raise ValueError("sampler.backend=ray needs sampler.num_samplers >= 1 (0 samples in the learner)")
        if self.sampler.strategy not in STRATEGIES:
            raise ValueError(f"sampler.strategy={self.sampler.strategy!r} unknown; valid: {list(STRATEGIES)}")
        if self.sampler.device not in ("cpu", "cuda") or self.learner.device not in DEVICES:
            raise ValueError(
                f"sampler.device={self.sampler.device!r} (valid: 'cpu', 'cuda') or learner.device="
                f"{self.learner.device!r} (valid: {list(DEVICES)}) invalid"
            )
        self.beta_schedule()  # validates the schedule's kind and values
        lr = self.learner
        if not 0 < lr.adam_eps < 1 or lr.refresh_every < 0 or self.sampler.beta.hold < 0:
            raise ValueError(
                f"learner.adam_eps={lr.adam_eps!r} (valid: 0 < eps < 1), learner.refresh_every="
                f"{lr.refresh_every!r} (valid: >= 0) or sampler.beta.hold={self.sampler.beta.hold!r} "
                "(valid: >= 0) invalid"
            )
        if not lr.learning_rate > 0 or lr.max_grad_norm < 0:
            raise ValueError(
                f"learner.learning_rate={lr.learning_rate!r} (valid: > 0) or learner.max_grad_norm="
                f"{lr.max_grad_norm!r} (valid: >= 0, 0 = no clipping) invalid"
            )
        if not 0 <= lr.min_updates_per_step <= lr.max_updates_per_step or lr.max_updates_per_step <= 0:
            raise ValueError(
                f"learner.min_updates_per_step={lr.min_updates_per_step!r} and max_updates_per_step="
                f"{lr.max_updates_per_step!r} invalid; valid: 0 <= min <= max, max > 0"
            )
        if not 0.0 <= lr.flip_prob <= 1.0 or not 0 <= lr.flip_burn_in < lr.window:
            raise ValueError(
                f"learner.flip_prob={lr.flip_prob!r} (valid: 0..1) or flip_burn_in={lr.flip_burn_in!r} "
                f"(valid: 0 <= burn-in < window={lr.window}) invalid"
            )
        self._check_perception()
        if not 0 <= lr.compress_level <= 9:
            raise ValueError(f"learner.compress_level={lr.compress_level!r} invalid; valid: 0..9")
        Setting.parse(self.eval_setting)  # 'nav-x' or 'meta-x'
        self._check_curriculum()
        if self.wandb not in ("offline", "online", "disabled"):
            raise ValueError(f"wandb={self.wandb!r} invalid; valid: 'offline', 'online', 'disabled'")

    @property
    def ablations(self) -> tuple[str, ...]:
        """The paper's ablations this config runs (empty for the full method).

        ``"no_curriculum"``: scripted opponents instead of the pool's teams; ``"no_attention"``: the
        student without its recurrent attention branch.
        """
        return tuple(
            name
            for name, on in (
                ("no_curriculum", bool(self.game.scripted)),
                ("no_attention", not self.student.attention),
            )
            if on
        )

    def _check_perception(self) -> None:
        lr = self.learner
        weights = {"perception_weight": lr.perception_weight, "perception_dice": lr.perception_dice}
        for key, value in weights.items():
            if not isinstance(value, int | float) or isinstance(value, bool) or not value >= 0:
                raise ValueError(f"learner.{key}={value!r} invalid; valid: a number >= 0 (0: off)")
        for key in ("color_jitter", "random_conv_prob", "paste_prob"):
            value = getattr(lr, key)
            if not isinstance(value, int | float) or isinstance(value, bool) or not 0 <= value <= 1:
                raise ValueError(f"learner.{key}={value!r} invalid; valid: 0..1 (0: off)")
        needs = [k for k in ("perception_weight", "paste_prob") if getattr(lr, k) > 0]
        if needs and not lr.labels:
            raise ValueError(f"learner.{needs[0]} > 0 needs the label maps: set learner.labels=true")
        if lr.perception_weight > 0 and not self.student.attention:
            raise ValueError(
                "learner.perception_weight > 0 reads the ConvLSTM attention state, which "
                "student.attention=false removes; valid: perception_weight=0 for that ablation"
            )

    def _check_curriculum(self) -> None:
        starts = [p.start for p in self.curriculum]
        if any(not isinstance(s, int) or s < 0 for s in starts) or starts != sorted(set(starts)):
            raise ValueError(f"curriculum starts {starts!r} invalid; valid: ints >= 0, strictly increasing")
        for k, p in enumerate(self.curriculum):
            n = p.navigator_games
            if n is not None and not 0 <= n <= self.sampler.games_per_sampler:
                raise ValueError(
                    f"curriculum[{k}].navigator_games={n!r} invalid; valid: 0 to "
                    f"sampler.games_per_sampler={self.sampler.games_per_sampler}"
                )
            try:
                _phase_game(self.game, p).env_config()
            except ValueError as e:
                raise ValueError(f"curriculum[{k}]: {e}") from None

    def phase(self, steps: int) -> int:
        """How many of the curriculum's boundaries (``sampler.navigator_from``, then each phase's
        ``start``) ``steps`` collected steps have passed; the samplers are rebuilt when it changes."""
        s = self.sampler
        joined = int(bool(s.navigator_games) and 0 < s.navigator_from <= steps)
        return joined + sum(p.start <= steps for p in self.curriculum)

    def at_step(self, steps: int) -> DistillConfig:
        """The config the samplers run with after ``steps`` collected steps: before
        ``sampler.navigator_from`` no navigator games; then the last curriculum phase begun, if any."""
        game, sampler = self.game, self.sampler
        if steps < sampler.navigator_from and sampler.navigator_games:
            sampler = replace(sampler, navigator_games=0)
        begun = [p for p in self.curriculum if p.start <= steps]
        if begun:
            game = _phase_game(game, begun[-1])
            if begun[-1].navigator_games is not None:
                sampler = replace(sampler, navigator_games=begun[-1].navigator_games)
        if game is self.game and sampler is self.sampler:
            return self
        # The phase's games, without the curriculum itself (the samplers do not need it).
        return replace(self, game=game, sampler=sampler, curriculum=())

    def beta_schedule(self) -> BetaSchedule:
        """The samplers' beta schedule (a callable of the collected env steps)."""
        b = self.sampler.beta
        return make_beta(b.kind, b.start, b.end, b.steps, b.decay, hold=b.hold)

    @classmethod
    def from_preset(cls, preset: str, overrides: list[str] | tuple[str, ...] = ()) -> DistillConfig:
        """A preset (``"quick"``, ``"cpu"``, ``"paper"`` or a YAML path) with ``key.sub=value`` overrides."""
        data: dict[str, Any] = load_preset("sb3_avt.configs", "distill", preset)
        return build(cls, apply_overrides(data, list(overrides)))


def _phase_game(game: DistillGameConfig, phase: CurriculumPhase) -> DistillGameConfig:
    changes = {
        "num_distractors": phase.num_distractors,
        "augment": phase.augment,
        "random_obstacles": phase.random_obstacles,
    }
    return replace(game, **{k: v for k, v in changes.items() if v is not None})
