"""End-to-end visual RL baselines (SPEC section 6) and the "w/o teacher-student" ablation.

The visual tracker (:class:`~sb3_avt.policies.visual.VisualTrackerPolicy`) learns from its camera
with RecurrentPPO, its critic sharing the encoder, against one of these opponents:

=============  ==================================================  ===========  =========
method         target / distractors                                distractors  attention
=============  ==================================================  ===========  =========
``sarl``       scripted navigator target                           0            no
``sarl+``      scripted navigator target and distractors           2            no
``advat``      a target learning adversarially (grounded state)    0            no
``advat+``     learning target, scripted navigator distractors     2            no
``no_teacher`` target-distractor teams drawn from the pool          2            yes
=============  ==================================================  ===========  =========

The paper's SARL and AD-VAT baselines have no recurrent attention, so the network's attention
branch is switched off for them; the ablation keeps the student's whole network and its replayed
multi-agent curriculum and only swaps DAgger for RL (``attention`` overrides either choice).

AD-VAT alternates phases, as the meta stage's self-play does: the tracker learns for
``phase_interactions`` game steps against the frozen current target, then the target (a meta policy,
:func:`~sb3_avt.policies.meta.meta_policy_kwargs`, reading the grounded state and the tracker's
action) learns for ``target_phase_interactions`` against the frozen current tracker, whose camera
the game keeps rendering. ``interactions`` counts the tracker's learning steps only, so every
method gets the same tracker budget; AD-VAT's target phases come on top (``state["game_steps"]``).

A run is resumable like :class:`~sb3_avt.selfplay.trainer.AlternatingSelfPlay`: every
``checkpoint_every`` game steps and at each phase end the models go to a private zoo in the run
folder and the counters and reward normalisers to ``state.json``. The final tracker (and AD-VAT's
target) is added to the output pool ``<out_zoo>/<method>`` (one pool per method, since a pool keys
entries by role and step) with ``metrics["method"]``.

Example:
    >>> config = VisualRLConfig.from_preset("quick", ["method=sarl+"])
    >>> trainer = VisualRLTrainer(config)  # doctest: +SKIP
    >>> entry = trainer.run()  # doctest: +SKIP
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.utils import set_random_seed
from tqdm.auto import tqdm

from sb3_avt.baselines.config import PAPER_NAMES, VisualRLConfig
from sb3_avt.common.actors import SB3Actor
from sb3_avt.common.config_io import save_run_info, to_dict
from sb3_avt.common.run_state import resume_model, save_run_checkpoint
from sb3_avt.common.trainer import StageTrainer
from sb3_avt.policies.fast_recurrent import FastRecurrentPPO
from sb3_avt.policies.meta import meta_policy_kwargs
from sb3_avt.policies.visual import VisualTrackerPolicy
from sb3_avt.pool.zoo import Entry, Zoo
from sb3_avt.selfplay.algorithm import SelfPlayPPO
from sb3_avt.selfplay.callbacks import phase_callbacks
from sb3_avt.selfplay.config import PPOConfig
from sb3_avt.selfplay.normalize import restore_normalizers
from sb3_avt.selfplay.opponents import PoolOpponents
from sb3_avt.selfplay.vec_env import FixedOpponents, OpponentSource, SelfPlayVecEnv, recent_stats


def _ppo_kwargs(ppo: PPOConfig) -> dict[str, Any]:
    return {name: getattr(ppo, name) for name in PPOConfig.__dataclass_fields__}


class VisualRLTrainer(StageTrainer):
    """Trains one visual RL baseline; ``run()`` trains until ``interactions`` and saves the tracker.

    Args:
        config: the resolved :class:`VisualRLConfig`.
        resume: continue from the run folder's last checkpoint (``ValueError`` if there is none).
        progress: show a progress bar over the tracker's interactions.
        log: called with a dict of figures at every checkpoint (e.g. wandb's ``log``).
        clock: wall-clock seconds for ``wall_seconds`` (``time.monotonic``; a test passes a fake one).

    Attributes:
        models: ``"tracker"`` (a ``FastRecurrentPPO`` with the visual policy) and, for AD-VAT,
            ``"target"`` (a ``SelfPlayPPO`` meta policy).
        envs: the matching single-learner games (:class:`~sb3_avt.selfplay.vec_env.SelfPlayVecEnv`).
        state: ``interactions`` (tracker), ``target_interactions``, ``game_steps``, ``phase``,
            ``phase_done``, ``wall_seconds`` and ``cpu_seconds`` (this process's, all attempts) and
            the reward normalisers.
    """

    def __init__(
        self,
        config: VisualRLConfig,
        resume: bool = False,
        progress: bool = True,
        log: Callable[[dict], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.clock = clock
        fresh = {
            "interactions": 0,
            "target_interactions": 0,
            "game_steps": 0,
            "phase": 0,
            "phase_done": 0,
            "wall_seconds": 0.0,
            "cpu_seconds": 0.0,
        }
        # the pool first: a missing or bad one fails before the run folder exists, not mid-run
        pool = Zoo.open(config.zoo) if config.method == "no_teacher" else None
        if pool is not None:
            pool.verify()
        super().__init__(
            config,
            config.run_dir,
            resume,
            progress,
            log,
            fresh=fresh,
            what=f"{config.method} training",
            budget_keys=("interactions", "wall_seconds", "cpu_seconds"),
        )
        for key in ("wall_seconds", "cpu_seconds"):  # a run from before the wall-clock budget
            self.state.setdefault(key, 0.0)
        self._since = (self.clock(), time.process_time())
        self.checkpoints = Zoo.create(self.run_dir / "checkpoint")
        set_random_seed(config.seed + self.state["game_steps"])
        self.roles: tuple[str, ...] = ("tracker", "target") if config.adversarial else ("tracker",)
        self.normalizers = restore_normalizers({r: self._ppo(r).gamma for r in self.roles}, self.state)
        self.pool = pool
        game = config.env_config()
        self.envs: dict[str, SelfPlayVecEnv] = {}
        self.models: dict[str, BaseAlgorithm] = {}
        try:
            for k, role in enumerate(self.roles):
                self.envs[role] = SelfPlayVecEnv(
                    game,
                    role,
                    FixedOpponents({}),
                    num_games=config.num_games,
                    seed=config.seed * 1000 + k + self.state["game_steps"],
                    normalizer=self.normalizers[role] if config.normalize_reward else None,
                )
            for role in self.roles:
                self.models[role] = self._model(role, resume)
        except BaseException:
            self.close()
            raise
        if not resume:
            save_run_info(self.run_dir, config, config.seed)
            self._checkpoint()

    def _ppo(self, role: str) -> PPOConfig:
        return self.config.tracker if role == "tracker" else self.config.target

    def _model(self, role: str, resume: bool) -> BaseAlgorithm:
        device = "cpu" if role == "target" else self.config.device
        if resume:
            return resume_model(
                self.checkpoints, role, self.envs[role], self.run_dir, self.state, device=device
            )
        common = dict(
            tensorboard_log=str(self.run_dir / "tb"),
            seed=self.config.seed + (0 if role == "tracker" else 1),
            device=device,
            **_ppo_kwargs(self._ppo(role)),
        )
        if role == "tracker":
            return FastRecurrentPPO(
                VisualTrackerPolicy,
                self.envs[role],
                policy_kwargs={"attention": self.config.use_attention, **self.config.network.policy_kwargs()},
                **common,
            )
        return SelfPlayPPO(
            "MultiInputLstmPolicy", self.envs[role], policy_kwargs=meta_policy_kwargs(role), **common
        )

    def _opponents(self, learner: str) -> OpponentSource:
        if learner == "target":
            return FixedOpponents({"tracker": SB3Actor(self.models["tracker"])})
        if self.pool is not None:
            return PoolOpponents(self.pool, self.config.strategy)
        if self.config.adversarial:
            return FixedOpponents({"target": SB3Actor(self.models["target"])})
        return FixedOpponents({})  # SARL: every other player follows the navigator

    # -- checkpoints ----------------------------------------------------------------------------
    def _stats(self) -> dict[str, float]:
        return recent_stats([self.envs["tracker"]])

    def _account_time(self) -> None:
        """Add the wall and CPU seconds since the last call to the run state."""
        wall, cpu = self.clock(), time.process_time()
        self.state["wall_seconds"] += wall - self._since[0]
        self.state["cpu_seconds"] += cpu - self._since[1]
        self._since = (wall, cpu)

    def _time_budgets(self) -> dict[str, float]:
        return {
            k: getattr(self.config, k)
            for k in ("wall_seconds", "cpu_seconds")
            if getattr(self.config, k) is not None
        }

    def time_used(self) -> float:
        """The share of the time budgets the run has used (all attempts): the smaller of its wall
        and CPU shares, so ``1.0`` once every budget given is spent (0 without budgets)."""
        budgets = self._time_budgets()
        if not budgets:
            return 0.0
        now = {
            "wall_seconds": self.clock() - self._since[0],
            "cpu_seconds": time.process_time() - self._since[1],
        }
        return min((self.state[k] + now[k]) / v for k, v in budgets.items())

    def seconds_left(self) -> float | None:
        """What is left of the time budgets as a share of them, ``1 - time_used()`` (``None``: no
        ``wall_seconds`` or ``cpu_seconds`` budget); the phase's stop callback reads
        :meth:`time_used` as its clock."""
        if not self._time_budgets():
            return None
        self._account_time()
        return 1.0 - self.time_used()

    def _checkpoint(self) -> None:
        self._account_time()
        self.state["normalizers"] = {r: n.state_dict() for r, n in self.normalizers.items()}
        save_run_checkpoint(self.checkpoints, self.models, self.state["game_steps"], self.state, self.run_dir)

    def checkpoint(self) -> None:
        """Save the models and the run state now, so ``resume=True`` continues from here (Ctrl-C)."""
        self._checkpoint()

    def _counter(self, role: str) -> Callable[[int], None]:
        key = "interactions" if role == "tracker" else "target_interactions"
        every = self.config.checkpoint_every

        def on_interactions(n: int) -> None:
            before = self.state["game_steps"]
            self.state[key] += n
            self.state["game_steps"] = before + n
            self.state["phase_done"] += n
            if self.state["game_steps"] // every > before // every:
                self._checkpoint()
                if self.log is not None:
                    self.log(
                        {k: self.state[k] for k in ("interactions", "target_interactions")} | self._stats()
                    )

        return on_interactions

    # -- training -------------------------------------------------------------------------------
    def _budget(self, role: str) -> int:
        config, state = self.config, self.state
        if role == "target":
            return config.target_phase_interactions - state["phase_done"]
        left = config.interactions - state["interactions"]
        return min(config.phase_interactions - state["phase_done"], left) if config.adversarial else left

    def run(self) -> Entry:
        """Train until ``interactions``; returns the output pool's entry of the final tracker."""
        total = self.config.interactions
        bar = tqdm(
            total=total,
            initial=min(self.state["interactions"], total),
            desc=self.config.method,
            unit="step",
            disable=not self.progress,
            dynamic_ncols=True,
        )
        try:
            while self.state["interactions"] < total:
                seconds = self.seconds_left()
                if seconds is not None and seconds <= 0:
                    break  # the time budget is spent
                role = self.roles[self.state["phase"] % len(self.roles)]
                budget = self._budget(role)
                if budget > 0:
                    before = self.state["phase_done"]
                    bar.set_description(f"{self.config.method} [{role}]")
                    env, model = self.envs[role], self.models[role]
                    env.opponents = self._opponents(role)
                    model._last_obs = None  # restart the games with this phase's opponents
                    model.learn(
                        total_timesteps=10**12,
                        callback=phase_callbacks(
                            env,
                            budget,
                            self._counter(role),
                            bar if role == "tracker" else None,
                            self.log,
                            f"{role}/",
                            seconds=seconds,
                            clock=self.time_used,
                        ),
                        reset_num_timesteps=False,
                        tb_log_name=f"{self.config.slug}_{role}",
                        progress_bar=False,
                    )
                    if self.state["phase_done"] - before < budget:  # stopped by the time budget
                        self._checkpoint()  # mid-phase: a resume with more time continues the phase
                        break
                self.state["phase"] += 1
                self.state["phase_done"] = 0
                self._checkpoint()
        finally:
            bar.close()
        return self._publish()

    def _publish(self) -> Entry:
        """Add the tracker (and AD-VAT's target) to the output pool at step ``interactions``."""
        out = Zoo.create(self.config.out_zoo)
        metrics = {
            "method": self.config.method,
            "paper_method": PAPER_NAMES[self.config.method],
            "attention": self.config.use_attention,
            "interactions": self.state["interactions"],
            "game_steps": self.state["game_steps"],
            "wall_seconds": round(self.state["wall_seconds"], 1),
            "cpu_seconds": round(self.state["cpu_seconds"], 1),
            "wall_seconds_budget": self.config.wall_seconds,
            **({"cpu_seconds_budget": self.config.cpu_seconds} if self.config.cpu_seconds else {}),
            **self._stats(),
        }
        run = self.run_id
        roles = ("tracker", "target") if "target" in self.models else ("tracker",)
        step = out.free_step(roles, self.state["interactions"], run)  # never replace another run's entry
        config = to_dict(self.config)
        if "target" in self.models:
            out.add(
                "target",
                self.models["target"],
                step,
                metrics=metrics,
                config=config,
                optimizer=False,
                run=run,
            )
        return out.add(
            "tracker", self.models["tracker"], step, metrics=metrics, config=config, optimizer=False, run=run
        )

    def close(self) -> None:
        """Close the games."""
        for env in self.envs.values():
            env.close()


__all__ = ["VisualRLConfig", "VisualRLTrainer"]
