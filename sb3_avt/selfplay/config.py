"""Configuration of the meta stage: alternating self-play and the tracker's fine-tuning."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from sb3_avt.common.config_io import apply_overrides, build, load_preset
from sb3_avt.common.validate import require_apart
from sb3_avt.envs.config import EnvConfig
from sb3_avt.envs.constants import COLLISION_PENALTY
from sb3_avt.envs.single_agent import ROLES
from sb3_avt.pool.zoo import STRATEGIES


@dataclass(frozen=True)
class GameConfig:
    """The game the meta policies play (grounded state only)."""

    scene: str = "simple_room"
    num_distractors: tuple[int, int] = (0, 4)
    max_steps: int = 500
    augment: bool = False
    augment_looks: str = "scene"  # what augment draws from: the room's textures (scene) or wide (EnvConfig)
    collision: str = "contact"  # which contacts are penalised: contact (any) or players (EnvConfig)
    player_contact_penalty: float = COLLISION_PENALTY  # a step touching another player (EnvConfig)
    range_readings: int = 0  # range readings of walls and obstacles in the tracker's state (EnvConfig)
    tracker_motion: bool = False  # the tracker's own velocity and blocked flag in its state (EnvConfig)
    # boxes of random size and place added to the room every episode, or a (low, high) range of
    # counts drawn per episode (EnvConfig)
    random_obstacles: int | tuple[int, int] = 0
    occupancy_grid: int = 0  # cells a side of the tracker's egocentric occupancy grid (0: none; EnvConfig)
    target_memory: bool = False  # where and how long ago the tracker last saw the target (EnvConfig)

    def env_config(self, scripted: tuple[str, ...] = ()) -> EnvConfig:
        return EnvConfig.of(self, observation="state", scripted=scripted)

    def tracker_readings(self, role: str) -> dict[str, Any]:
        """The extra readings of ``role``'s state as :func:`~sb3_avt.policies.meta.meta_policy_kwargs`
        arguments: the tracker's, from this game; none for target and distractors."""
        mine = role == "tracker"
        return {
            "range_readings": self.range_readings if mine else 0,
            "motion": self.tracker_motion and mine,
            "occupancy_grid": self.occupancy_grid if mine else 0,
            "target_memory": self.target_memory and mine,
        }


@dataclass(frozen=True)
class PPOConfig:
    """RecurrentPPO hyper-parameters of one role (``n_steps`` per slot)."""

    learning_rate: float = 3e-4
    n_steps: int = 128
    batch_size: int = 512
    n_epochs: int = 4
    gamma: float = 0.95
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5

    def validate(self, where: str) -> None:
        for name in ("learning_rate", "gamma", "gae_lambda", "clip_range", "max_grad_norm"):
            v = getattr(self, name)
            if not v > 0:
                raise ValueError(f"{where}.{name}={v!r} invalid; valid: > 0")
        if not 0 < self.gamma < 1:
            raise ValueError(f"{where}.gamma={self.gamma!r} invalid; valid: 0 < gamma < 1")
        for name in ("n_steps", "batch_size", "n_epochs"):
            v = getattr(self, name)
            if v < 1:
                raise ValueError(f"{where}.{name}={v!r} invalid; valid: a positive int")


@dataclass(frozen=True)
class SelfPlayConfig:
    """Alternating self-play.

    Attributes:
        total_interactions: game steps over all phases (the paper: 2M).
        phase_interactions: game steps of one phase before the next role trains.
        order: the roles' training order, repeated.
        snapshot_every: add target, distractor and tracker snapshots to the pool every this many
            interactions (the SPEC: 50K).
        num_games: games run side by side.
        strategy: how the tracker's opponents are drawn from the pool each episode.
        normalize_reward: one running reward normaliser per role.
        backend: ``"local"`` (the games in this process) or ``"ray"`` (``ray_actors`` Ray actors,
            ``num_games`` games each: :mod:`sb3_avt.selfplay.ray_vec_env`; ``pip install 'sb3_avt[ray]'``).
        ray_actors: actors of the Ray backend (so ``ray_actors x num_games`` games in all). The
            fine-tuning runs on the same backend, its ``finetune.num_games`` split evenly over the
            actors (the same games and batches as the local backend's).
        ray_address: the Ray cluster to join (``null``: ``RAY_ADDRESS``, else a local instance).
    """

    total_interactions: int = 2_000_000
    phase_interactions: int = 50_000
    order: tuple[str, ...] = ("tracker", "target", "distractor")
    snapshot_every: int = 50_000
    num_games: int = 8
    strategy: str = "mostly_latest"
    normalize_reward: bool = True
    backend: str = "local"
    ray_actors: int = 2
    ray_address: str | None = None


BACKENDS = ("local", "ray")


@dataclass(frozen=True)
class PolishConfig:
    """A second fine-tuning that continues the first's meta tracker (issue 14; 0 interactions: none).

    The same games, opponents, discount and GAE lambda as the first fine-tuning, for
    ``interactions`` more at ``learning_rate``, with the entropy bonus ``ent_coef`` (``None``: the
    first fine-tuning's). It adds its tracker to the pool as the meta tracker at step ``first's
    step + interactions``; its run lives in ``run_dir/polish``. The paper preset: 1M at lr 1e-4 without
    the entropy bonus, which made zoo/meta's teacher (results/teacher_levers).
    """

    interactions: int = 0
    learning_rate: float = 1e-4
    ent_coef: float | None = 0.0


@dataclass(frozen=True)
class FinetuneConfig:
    """Fine-tuning the meta tracker against opponents drawn from the whole pool.

    ``gamma``, ``gae_lambda`` and ``ent_coef`` (optional) replace the discount, the GAE lambda and
    the entropy bonus the tracker was trained with; ``None`` keeps them. ``navigator_games`` of the ``num_games`` games have their
    target and distractors driven by the scripted navigator (the Nav-x walkers) instead of by pool
    teams; 0, the SPEC's fine-tuning, uses pool teams only. ``num_distractors`` and
    ``player_contact_penalty`` and ``tracker_motion`` (optional) replace the ``game`` section's for
    the fine-tuning games only, so that the self-play of the same preset keeps the game's (``None``
    keeps them; issue 14). A tracker that did not read its motion in self-play starts reading it
    with those inputs' weights at zero (:func:`~sb3_avt.policies.meta.widen_inputs`).
    ``start_step`` names the pool's tracker entry to fine-tune (``None``, the SPEC's: the latest
    self-play snapshot); a meta tracker's step continues its fine-tuning (issue 14's longer runs).
    ``keep_every`` also keeps the tracker every this many fine-tuning interactions in a pool of its
    own, ``run_dir/finetune/curve``, for a learning curve (``None``: only the final one, in the pool).
    ``polish`` is a second fine-tuning of the result (:class:`PolishConfig`; none by default).
    """

    interactions: int = 500_000
    learning_rate: float = 5e-4
    strategy: str = "uniform"
    num_games: int = 8
    gamma: float | None = None
    gae_lambda: float | None = None
    ent_coef: float | None = None
    navigator_games: int = 0
    num_distractors: tuple[int, int] | None = None
    player_contact_penalty: float | None = None
    tracker_motion: bool | None = None
    start_step: int | None = None
    keep_every: int | None = None
    polish: PolishConfig = field(default_factory=PolishConfig)

    def overrides(self) -> dict[str, float]:
        """The RecurrentPPO arguments that replace the loaded tracker's (learning rate included)."""
        names = ("gamma", "gae_lambda", "ent_coef")
        extra = {k: getattr(self, k) for k in names if getattr(self, k) is not None}
        return {"learning_rate": self.learning_rate, **extra}


POOL_MODES = ("own", "append")


@dataclass(frozen=True)
class MetaConfig:
    """Everything the meta stage needs; ``MetaConfig.from_preset("quick")`` or ``"paper"``.

    ``pool_mode``: ``"own"`` (the default) refuses a fresh run into a pool that holds another run's
    entries; ``"append"`` shares it (this run also draws the other runs' snapshots as opponents,
    and adds its own beside theirs, at the next free step where one is taken).
    """

    seed: int = 0
    zoo: str = "zoo/meta"
    run_dir: str = "runs/meta"
    pool_mode: str = "own"
    game: GameConfig = field(default_factory=GameConfig)
    selfplay: SelfPlayConfig = field(default_factory=SelfPlayConfig)
    tracker: PPOConfig = field(default_factory=PPOConfig)
    target: PPOConfig = field(default_factory=lambda: PPOConfig(ent_coef=0.03))
    distractor: PPOConfig = field(default_factory=lambda: PPOConfig(ent_coef=0.03))
    finetune: FinetuneConfig = field(default_factory=FinetuneConfig)
    threads: int = 1
    wandb: str = "offline"

    def __post_init__(self) -> None:
        require_apart(self.zoo, self.run_dir, ("zoo", "run_dir"))
        self.game.env_config()  # validates scene and distractor range
        try:
            self.finetune_env_config()  # and the fine-tuning's replacements
        except ValueError as e:
            raise ValueError(f"finetune: {e}") from None
        sp = self.selfplay
        bad = [r for r in sp.order if r not in ROLES]
        if bad or not sp.order:
            raise ValueError(f"selfplay.order {list(sp.order)} invalid; valid roles: {list(ROLES)}")
        if sp.backend not in BACKENDS:
            raise ValueError(f"selfplay.backend={sp.backend!r} unknown; valid: {list(BACKENDS)}")
        for name in ("total_interactions", "phase_interactions", "snapshot_every", "num_games", "ray_actors"):
            if getattr(sp, name) < 1:
                raise ValueError(f"selfplay.{name}={getattr(sp, name)!r} invalid; valid: a positive int")
        for where, strategy in (
            ("selfplay.strategy", sp.strategy),
            ("finetune.strategy", self.finetune.strategy),
        ):
            if strategy not in STRATEGIES:
                raise ValueError(f"{where}={strategy!r} unknown; valid: {list(STRATEGIES)}")
        for role in ROLES:
            self.ppo(role).validate(role)
        g, ent = self.finetune.gamma, self.finetune.ent_coef
        if g is not None and not 0 < g < 1:
            raise ValueError(f"finetune.gamma={g!r} invalid; valid: null or 0 < gamma < 1")
        if ent is not None and not ent >= 0:
            raise ValueError(f"finetune.ent_coef={ent!r} invalid; valid: null or >= 0")
        lam = self.finetune.gae_lambda
        if lam is not None and not 0 < lam <= 1:
            raise ValueError(f"finetune.gae_lambda={lam!r} invalid; valid: null or 0 < gae_lambda <= 1")
        ft = self.finetune
        if ft.num_games < 1:
            raise ValueError(f"finetune.num_games={ft.num_games!r} invalid; valid: a positive int")
        if sp.backend == "ray" and ft.num_games % sp.ray_actors:
            raise ValueError(
                f"finetune.num_games={ft.num_games} invalid with selfplay.backend=ray; valid: a multiple of "
                f"selfplay.ray_actors={sp.ray_actors} (the fine-tuning's games are split evenly over the actors)"
            )
        if not 0 <= ft.navigator_games <= ft.num_games:
            raise ValueError(
                f"finetune.navigator_games={ft.navigator_games!r} invalid; valid: 0 to "
                f"finetune.num_games={ft.num_games}"
            )
        start = ft.start_step
        if start is not None and (type(start) is not int or start < 0):
            raise ValueError(
                f"finetune.start_step={start!r} invalid; valid: null or a tracker step of the pool"
            )
        keep = ft.keep_every
        if keep is not None and (type(keep) is not int or keep < 1):
            raise ValueError(f"finetune.keep_every={keep!r} invalid; valid: null or a positive int")
        polish = ft.polish
        if type(polish.interactions) is not int or polish.interactions < 0:
            raise ValueError(
                f"finetune.polish.interactions={polish.interactions!r} invalid; valid: 0 (no second "
                "fine-tuning) or a positive int"
            )
        if not polish.learning_rate > 0:
            raise ValueError(f"finetune.polish.learning_rate={polish.learning_rate!r} invalid; valid: > 0")
        if polish.ent_coef is not None and not polish.ent_coef >= 0:
            raise ValueError(f"finetune.polish.ent_coef={polish.ent_coef!r} invalid; valid: null or >= 0")
        if self.wandb not in ("offline", "online", "disabled"):
            raise ValueError(f"wandb={self.wandb!r} invalid; valid: 'offline', 'online', 'disabled'")
        if self.threads < 1:
            raise ValueError(f"threads={self.threads!r} invalid; valid: a positive int")
        if self.pool_mode not in POOL_MODES:
            raise ValueError(f"pool_mode={self.pool_mode!r} invalid; valid: {list(POOL_MODES)}")

    def finetune_env_config(self) -> EnvConfig:
        """The fine-tuning games' world: the ``game`` section's, with ``finetune``'s replacements."""
        ft, game = self.finetune, self.game
        return dataclasses.replace(
            game,
            num_distractors=game.num_distractors if ft.num_distractors is None else ft.num_distractors,
            player_contact_penalty=(
                game.player_contact_penalty
                if ft.player_contact_penalty is None
                else ft.player_contact_penalty
            ),
            tracker_motion=game.tracker_motion if ft.tracker_motion is None else ft.tracker_motion,
        ).env_config()

    def polish_config(self, start_step: int) -> MetaConfig:
        """The config of the second fine-tuning (``finetune.polish``), which continues the meta
        tracker the first wrote at ``start_step``: the first's, with the polish's budget, learning
        rate and entropy bonus (and no polish of its own)."""
        ft = self.finetune
        p = ft.polish
        return dataclasses.replace(
            self,
            finetune=dataclasses.replace(
                ft,
                interactions=p.interactions,
                learning_rate=p.learning_rate,
                ent_coef=ft.ent_coef if p.ent_coef is None else p.ent_coef,
                start_step=start_step,
                polish=PolishConfig(),
            ),
        )

    def ppo(self, role: str) -> PPOConfig:
        if role not in ROLES:
            raise ValueError(f"unknown role {role!r}; valid: {list(ROLES)}")
        return getattr(self, role)

    @classmethod
    def from_preset(cls, preset: str, overrides: list[str] | tuple[str, ...] = ()) -> MetaConfig:
        """A preset (``"quick"``, ``"paper"`` or a YAML path) with ``key.sub=value`` overrides."""
        data: dict[str, Any] = load_preset("sb3_avt.configs", "meta", preset)
        return build(cls, apply_overrides(data, list(overrides)))
