"""Alternating self-play of the meta policies (SPEC section 4), resumable, with a snapshot pool.

Phases train tracker, target and distractors in turn with RecurrentPPO while the other roles are
frozen: the tracker faces target-distractor teams drawn from the pool every episode; the target
and the distractors face the current tracker and each other's current policy. Every
``snapshot_every`` interactions (game steps, all phases together) the three current policies are
added to the pool, and the run is checkpointed: the three models (through a private zoo, so they
load without unpickling) and ``state.json`` (interactions, phase, reward normalisers). A run
killed at any point resumes from its last checkpoint; pool entries written after it are replaced
when re-trained (same role and step), never duplicated.

:class:`TrackerFinetuner` then fine-tunes the tracker against opponents drawn from the whole pool.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from stable_baselines3.common.utils import set_random_seed
from tqdm.auto import tqdm

from sb3_avt.common.actors import SB3Actor
from sb3_avt.common.config_io import save_run_info, to_dict
from sb3_avt.common.run_state import (
    checkpoint_entry,
    resume_model,
    save_run_checkpoint,
)
from sb3_avt.common.trainer import StageTrainer
from sb3_avt.envs.observations import STATE_READINGS, TrackerView, game_spaces
from sb3_avt.envs.single_agent import ROLES
from sb3_avt.policies.meta import meta_policy_kwargs
from sb3_avt.pool.zoo import Entry, Zoo, ZooError
from sb3_avt.selfplay.algorithm import SelfPlayPPO
from sb3_avt.selfplay.callbacks import phase_callbacks
from sb3_avt.selfplay.config import MetaConfig
from sb3_avt.selfplay.normalize import ReturnNormalizer, restore_normalizers
from sb3_avt.selfplay.opponents import PoolOpponents
from sb3_avt.selfplay.vec_env import FixedOpponents, SelfPlayVecEnv, recent_stats
from sb3_avt.selfplay.widen import widened_model

if TYPE_CHECKING:
    from sb3_avt.selfplay.ray_vec_env import RaySelfPlayVecEnv


class AlternatingSelfPlay(StageTrainer):
    """The meta stage's self-play; ``run()`` trains until the interaction budget is spent.

    Args:
        config: the resolved :class:`MetaConfig`.
        resume: continue from ``run_dir``'s last checkpoint (``ValueError`` if there is none).
        progress: show a progress bar.
        log: called with a dict of figures at every snapshot (e.g. wandb's ``log``).
    """

    def __init__(
        self,
        config: MetaConfig,
        resume: bool = False,
        progress: bool = True,
        log: Callable[[dict], None] | None = None,
    ) -> None:
        super().__init__(
            config,
            config.run_dir,
            resume,
            progress,
            log,
            fresh={"interactions": 0, "phase": 0, "phase_done": 0},
            what="self-play",
            budget_keys=("selfplay.total_interactions",),
            # fine-tuning keeps its own config in run_dir/finetune; where the games run may change
            ignored=("wandb", "finetune", "selfplay.backend", "selfplay.ray_address"),
        )
        self.pool = Zoo.create(config.zoo)
        # a bad entry fails here, not when the tracker draws it mid-run
        self.pool.verify(expect=game_spaces())
        # claimed (without pool_mode=append) in one step: two runs never both write into it as its owner
        self.pool.claim(
            self.run_id,
            share=config.pool_mode == "append",
            how=f"--set zoo=zoo/<new name>, or --set pool_mode=append to share {config.zoo} with them",
            resume=resume,
        )
        try:
            self._start(config, resume)
        except BaseException:
            if not resume:
                self.pool.release(self.run_id)  # refused before it wrote: the pool is free again
            raise

    def _start(self, config: MetaConfig, resume: bool) -> None:
        """The games, the three models and (a fresh run) the run's info and step-0 snapshots."""
        self.checkpoints = Zoo.create(self.run_dir / "checkpoint")
        set_random_seed(config.seed + self.state["interactions"])
        self.normalizers = restore_normalizers({r: config.ppo(r).gamma for r in ROLES}, self.state)
        self.envs = {}
        try:
            for k, role in enumerate(ROLES):
                self.envs[role] = self._env(role, config.seed * 1000 + k + self.state["interactions"])
        except BaseException:
            self.close()
            raise
        self.models = {role: self._model(role, resume) for role in ROLES}
        if not resume:
            save_run_info(self.run_dir, config, config.seed)
            for role in ("target", "distractor", "tracker"):
                self.pool.add(
                    role,
                    self.models[role],
                    0,
                    metrics={"note": "initial random policy"},
                    config=to_dict(config),
                    if_exists="skip",
                    optimizer=False,
                    run=self.run_id,
                )
            self._checkpoint()

    def _env(self, role: str, seed: int) -> SelfPlayVecEnv | RaySelfPlayVecEnv:
        """The learner ``role``'s games: in this process, or on Ray actors (``selfplay.backend``)."""
        sp, game = self.config.selfplay, self.config.game.env_config()
        normalizer = self.normalizers[role] if sp.normalize_reward else None
        if sp.backend == "local":
            return SelfPlayVecEnv(
                game, role, FixedOpponents({}), num_games=sp.num_games, seed=seed, normalizer=normalizer
            )
        from sb3_avt.selfplay.ray_vec_env import RaySelfPlayVecEnv

        return RaySelfPlayVecEnv(
            game,
            role,
            FixedOpponents({}),
            num_actors=sp.ray_actors,
            games_per_actor=sp.num_games,
            seed=seed,
            normalizer=normalizer,
            ray_address=sp.ray_address,
            # Three learners' games, of which one steps at a time: each actor reserves a third of a CPU.
            num_cpus=1.0 / len(ROLES),
        )

    def _model(self, role: str, resume: bool) -> SelfPlayPPO:
        ppo = self.config.ppo(role)
        if resume:
            return resume_model(self.checkpoints, role, self.envs[role], self.run_dir, self.state)
        return SelfPlayPPO(
            "MultiInputLstmPolicy",
            self.envs[role],
            learning_rate=ppo.learning_rate,
            n_steps=ppo.n_steps,
            batch_size=ppo.batch_size,
            n_epochs=ppo.n_epochs,
            gamma=ppo.gamma,
            gae_lambda=ppo.gae_lambda,
            clip_range=ppo.clip_range,
            ent_coef=ppo.ent_coef,
            vf_coef=ppo.vf_coef,
            max_grad_norm=ppo.max_grad_norm,
            policy_kwargs=meta_policy_kwargs(role, **self.config.game.tracker_readings(role)),
            tensorboard_log=str(self.run_dir / "tb"),
            seed=self.config.seed + ROLES.index(role),
            device="cpu",
        )

    # -- opponents ------------------------------------------------------------------------------
    def _opponents(self, role: str):
        frozen = {r: SB3Actor(self.models[r]) for r in ROLES if r != role}
        if role == "tracker":
            return PoolOpponents(self.pool, self.config.selfplay.strategy)
        return FixedOpponents(frozen)

    # -- checkpoints ----------------------------------------------------------------------------
    def _stats(self) -> dict[str, float]:
        return recent_stats(self.envs.values())

    def checkpoint(self) -> None:
        """Save the models and the run state now, so ``resume=True`` continues from here (Ctrl-C)."""
        self._checkpoint()

    def _checkpoint(self) -> None:
        """Save the three models and the run state (see :func:`~sb3_avt.common.run_state.save_run_checkpoint`)."""
        self.state["normalizers"] = {r: n.state_dict() for r, n in self.normalizers.items()}
        save_run_checkpoint(
            self.checkpoints, self.models, self.state["interactions"], self.state, self.run_dir
        )

    def _on_interactions(self, n: int) -> None:
        every = self.config.selfplay.snapshot_every
        before = self.state["interactions"]
        self.state["interactions"] = before + n
        self.state["phase_done"] += n
        if _crossed(before, self.state["interactions"], every):
            roles = ("target", "distractor", "tracker")
            # In a shared pool (pool_mode "append") another run may hold this step: take the next free one.
            step = self.pool.free_step(roles, (self.state["interactions"] // every) * every, self.run_id)
            metrics = {**self._stats(), "interactions": self.state["interactions"]}
            for role in roles:
                self.pool.add(
                    role,
                    self.models[role],
                    step,
                    metrics=metrics,
                    config=to_dict(self.config),
                    optimizer=False,
                    run=self.run_id,
                )
            self._checkpoint()
            if self.log is not None:
                self.log({"interactions": step, **metrics, "pool_size": len(self.pool.entries("target"))})

    # -- training -------------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Train phase after phase until ``total_interactions``; returns the final state."""
        sp = self.config.selfplay
        bar = tqdm(
            total=sp.total_interactions,
            initial=self.state["interactions"],
            desc="self-play",
            unit="step",
            disable=not self.progress,
            dynamic_ncols=True,
        )
        try:
            while self.state["interactions"] < sp.total_interactions:
                role = sp.order[self.state["phase"] % len(sp.order)]
                budget = min(
                    sp.phase_interactions - self.state["phase_done"],
                    sp.total_interactions - self.state["interactions"],
                )
                bar.set_description(f"self-play [{role}]")
                env, model = self.envs[role], self.models[role]
                env.opponents = self._opponents(role)
                model._last_obs = None  # restart the games with this phase's opponents
                callback = phase_callbacks(env, budget, self._on_interactions, bar, self.log, f"{role}/")
                model.learn(
                    total_timesteps=10**12,
                    callback=callback,
                    reset_num_timesteps=False,
                    tb_log_name=role,
                    progress_bar=False,
                )
                self.state["phase"] += 1
                self.state["phase_done"] = 0
                self._checkpoint()
        finally:
            bar.close()
        return dict(self.state)

    def close(self) -> None:
        for env in reversed(list(self.envs.values())):  # the first Ray VecEnv started Ray: last out
            env.close()


class TrackerFinetuner(StageTrainer):
    """Fine-tunes the pool's latest tracker against opponents drawn from the whole pool (SPEC: 0.5M, lr 5e-4).

    Resumable like self-play: its checkpoint and state live in ``run_dir/<folder>`` (``finetune``;
    the second fine-tuning's, ``polish``: :class:`~sb3_avt.selfplay.polish.MetaTrackerFinetune`).
    The result is added to the pool as the tracker at step ``start step + fine-tune interactions``,
    with ``metrics["meta_tracker"] = True``. It does not run ``finetune.polish``.
    """

    def __init__(
        self,
        config: MetaConfig,
        resume: bool = False,
        progress: bool = True,
        log: Callable[[dict], None] | None = None,
        folder: str = "finetune",
    ) -> None:
        super().__init__(
            config,
            Path(config.run_dir) / folder,
            resume,
            progress,
            log,
            fresh={},
            what="fine-tuning",
            budget_keys=("finetune.interactions",),
            # self-play's budget, not fine-tuning's; where the games run; the second fine-tuning's
            # (it has a run of its own)
            ignored=(
                "wandb",
                "selfplay.total_interactions",
                "selfplay.backend",
                "selfplay.ray_address",
                "finetune.polish",
            ),
        )
        self.pool = Zoo.open(config.zoo)
        self.pool.verify(expect=game_spaces())
        if not self.pool.entries("target") or not self.pool.entries("tracker"):
            raise ZooError(f"pool {config.zoo} has no tracker or no target snapshot: run train_meta first")
        self.checkpoints = Zoo.create(self.run_dir / "checkpoint")
        ft = config.finetune
        gamma = config.tracker.gamma if ft.gamma is None else ft.gamma
        if resume:
            source, entry = self.checkpoints, checkpoint_entry(self.checkpoints, self.state, "tracker")
        else:
            source = self.pool
            entry = self._start_entry(ft.start_step)
        # what the tracker reads against what the fine-tuning's games give, before any game starts
        space = source.spaces(entry)[0]
        world = config.finetune_env_config()
        wanted = {k: getattr(world, k) for k in STATE_READINGS}
        has = dict(zip(STATE_READINGS, TrackerView.of(space).all_readings().values(), strict=True))
        widen = wanted != has
        if widen and (resume or not all(not has[k] or has[k] == wanted[k] for k in STATE_READINGS)):
            raise ValueError(
                f"the fine-tuning's games give occupancy_grid={wanted['occupancy_grid']}, target_memory="
                f"{wanted['target_memory']}, range_readings={wanted['range_readings']} and tracker_motion="
                f"{wanted['tracker_motion']} (game.*, finetune.tracker_motion), but the tracker at step "
                f"{entry.step} of {source.root} reads {has['range_readings']} range readings and motion="
                f"{has['tracker_motion']}; valid: the tracker's own (its occupancy_grid="
                f"{has['occupancy_grid']}, target_memory={has['target_memory']}), or more inputs than a "
                "tracker has (it starts without them)"
            )
        if not resume:
            self.state.update({"interactions": 0, "start_step": entry.step})
            save_run_info(self.run_dir, config, config.seed)
        # the run's draws follow from its seed and progress, not from what this process ran before
        # (MetaTrackerFinetune runs the second fine-tuning after the first in one process)
        set_random_seed(config.seed + self.state["interactions"])
        self.curve = self._curve(ft.keep_every, resume)
        self.env = self._games(ReturnNormalizer(gamma=gamma))
        try:
            if widen:
                # Issue 14's levers tried as a fine-tuning: a tracker without range readings or its
                # own motion starts with their LSTM input weights at zero (widen_inputs).
                self.model = widened_model(source, entry, self.env, ft.overrides())
            else:
                self.model = source.load(entry, env=self.env, **ft.overrides())
        except BaseException:
            self.env.close()  # the games (and a Ray instance this run started) end with the refusal
            raise
        self.model.tensorboard_log = str(self.run_dir / "tb")
        if "normalizer" in self.state:
            self.env.normalizer.load_state_dict(self.state["normalizer"])
        self._every = max(1, config.selfplay.snapshot_every)

    def _games(self, normalizer: ReturnNormalizer) -> SelfPlayVecEnv | RaySelfPlayVecEnv:
        """The fine-tuning's ``finetune.num_games`` games: in this process, or split evenly over
        ``selfplay.ray_actors`` Ray actors (``selfplay.backend: ray``), the walkers' games the last
        ones either way, so that the rollouts and PPO's batches are those of the local backend."""
        config, ft, sp = self.config, self.config.finetune, self.config.selfplay
        opponents = PoolOpponents(self.pool, ft.strategy)
        seed = config.seed + 7919
        if sp.backend == "local":
            return SelfPlayVecEnv(
                config.finetune_env_config(),
                "tracker",
                opponents,
                num_games=ft.num_games,
                seed=seed,
                normalizer=normalizer,
                scripted_games=ft.navigator_games,
            )
        from sb3_avt.selfplay.ray_vec_env import RaySelfPlayVecEnv

        return RaySelfPlayVecEnv(
            config.finetune_env_config(),
            "tracker",
            opponents,
            num_actors=sp.ray_actors,
            games_per_actor=ft.num_games // sp.ray_actors,
            seed=seed,
            normalizer=normalizer,
            ray_address=sp.ray_address,
            scripted_games=ft.navigator_games,
        )

    def _start_entry(self, step: int | None) -> Entry:
        """The tracker to fine-tune: the latest self-play snapshot, or the entry at ``step``."""
        trackers = self.pool.entries("tracker")
        if step is None:
            return max(
                (e for e in trackers if not e.metrics.get("meta_tracker") and not e.metrics.get("student")),
                key=lambda e: e.step,
            )
        found = [e for e in trackers if e.step == step and not e.metrics.get("student")]
        if not found:
            valid = sorted({e.step for e in trackers if not e.metrics.get("student")})
            raise ValueError(
                f"finetune.start_step={step} is not a tracker of {self.pool.root}; valid: null or one of {valid}"
            )
        return found[0]

    def _curve(self, every: int | None, resume: bool) -> Zoo | None:
        """The pool of the trackers kept every ``finetune.keep_every`` interactions (``None``: none
        kept). A resumed run drops those kept after its checkpoint: it trains them again."""
        if every is None:
            return None
        curve = Zoo.create(self.run_dir / "curve")
        if resume:
            last = self.state["start_step"] + self.state["interactions"]
            for e in curve.entries("tracker"):
                if e.step > last:
                    curve.remove("tracker", e.step, run=e.run)
        return curve

    def checkpoint(self) -> None:
        """Save the models and the run state now, so ``resume=True`` continues from here (Ctrl-C)."""
        self._checkpoint()

    def _keep(self) -> None:
        """Add the tracker as it is now to ``run_dir/finetune/curve`` (``finetune.keep_every``)."""
        assert self.curve is not None
        done = self.state["interactions"]
        metrics = {"finetune_interactions": done, "start_step": self.state["start_step"]}
        self.curve.add(
            "tracker", self.model, self.state["start_step"] + done, metrics=metrics, run=self.run_id
        )

    def _checkpoint(self) -> None:
        self.state["normalizer"] = self.env.normalizer.state_dict()
        save_run_checkpoint(
            self.checkpoints, {"tracker": self.model}, self.state["interactions"], self.state, self.run_dir
        )

    def _on_interactions(self, n: int) -> None:
        before = self.state["interactions"]
        self.state["interactions"] = after = before + n
        if _crossed(before, after, self.config.finetune.keep_every):
            self._keep()
        if _crossed(before, after, self._every):
            self._checkpoint()
            stats = list(self.env.episode_stats)
            if self.log is not None and stats:
                self.log(
                    {
                        "finetune_interactions": self.state["interactions"],
                        "finetune_success": float(np.mean([s["success"] for s in stats])),
                    }
                )

    def run(self) -> Any:
        """Fine-tune until the budget is spent; returns the pool entry of the meta tracker."""
        total = self.config.finetune.interactions
        bar = tqdm(
            total=total,
            initial=self.state["interactions"],
            desc="fine-tune [tracker]",
            unit="step",
            disable=not self.progress,
            dynamic_ncols=True,
        )
        try:
            remaining = total - self.state["interactions"]
            if remaining > 0:
                callback = phase_callbacks(
                    self.env, remaining, self._on_interactions, bar, self.log, "finetune/"
                )
                self.model.learn(
                    total_timesteps=10**12,
                    callback=callback,
                    reset_num_timesteps=False,
                    tb_log_name="finetune",
                    progress_bar=False,
                )
            self._checkpoint()
        finally:
            bar.close()
        stats = list(self.env.episode_stats)
        metrics = {
            "meta_tracker": True,
            "finetune_interactions": self.state["interactions"],
            "start_step": self.state["start_step"],  # the self-play snapshot it was fine-tuned from
            "recent_success": float(np.mean([s["success"] for s in stats])) if stats else None,
        }
        step = self.pool.free_step(
            "tracker", self.state["start_step"] + self.state["interactions"], self.run_id
        )
        return self.pool.add(
            "tracker", self.model, step, metrics=metrics, config=to_dict(self.config), run=self.run_id
        )

    def close(self) -> None:
        self.env.close()


def _crossed(before: int, after: int, every: int | None) -> bool:
    """Whether a multiple of ``every`` lies in ``(before, after]`` (``None``: never)."""
    return every is not None and after // every > before // every
