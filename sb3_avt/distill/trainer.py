"""DAgger from the meta tracker to the visual student (SPEC section 5): samplers, buffer, learner, run folder.

Flow: samplers (``num_samplers`` processes, or one in this process when 0) run the student in pool
games and send teacher-labelled episodes; the learner adds them to the :class:`EpisodeBuffer` and
trains on windows drawn from it, publishing the student's parameters every ``publish_every``
updates. Before any sampling starts, the trainer checks the pool (a target, distractors if any,
their spaces), the teacher (a recurrent policy on the grounded state) and the image size.

Ratio control, with ``steps`` the env steps of the episodes taken into the buffer and ``updates``
the learner updates done so far:

- ``updates >= max_updates_per_step * steps``: the learner is ahead and waits for episodes;
- ``updates < min_updates_per_step * steps``: the learner is behind and stops taking episodes out
  of the bounded queue until it catches up; the queue fills (``queue_size`` episodes) and the
  samplers block on it, so collection is throttled to the learner's speed;
- in between, it takes whatever is queued and keeps updating.

Hence ``min * steps - 1 < updates <= max * steps + 1`` whenever the buffer holds ``learning_starts``
episodes (in-process sampling alternates and sits at the maximum). Episodes still in the queue or
in a sampler are not counted yet: at most ``queue_size + num_samplers`` episodes of slack.

Run folder (``run_dir``): ``config.yaml``, ``run.json`` (command, git revision, seed), ``state.json``
(steps, updates, episodes), ``checkpoint/`` (the student with its Adam state, through a private zoo,
so it loads without unpickling), ``tb/`` (tensorboard) and wandb's offline files. ``resume`` reloads
the student and its optimizer and the counters; the buffer starts empty again (the samplers refill
it before the first update, ``learning_starts``). The final student is added to the pool as role
``"tracker"`` with ``metrics["student"] = True`` at step ``teacher step + collected steps``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch as th
from torch.utils.tensorboard import SummaryWriter
from tqdm.auto import tqdm

from sb3_avt.common.allocator import keep_freed_memory
from sb3_avt.common.config_io import save_run_info, to_dict
from sb3_avt.common.run_state import checkpoint_entry, save_run_checkpoint
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.common.trainer import StageTrainer
from sb3_avt.distill.buffer import Episode, EpisodeBuffer
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.learner import make_learner
from sb3_avt.distill.models import (
    check_pool,
    init_from_student,
    load_teacher,
    make_student,
    resolve_device,
    set_learning_rate,
    state_dict_to_numpy,
    teacher_entry,
)
from sb3_avt.distill.sampler import DaggerSampler, make_sampler
from sb3_avt.distill.workers import SamplerProcesses
from sb3_avt.envs.observations import game_spaces
from sb3_avt.policies.visual import VisualTrackerPolicy
from sb3_avt.pool.zoo import Entry, Zoo

#: The perception loss's figures logged beside the KL (when the loss is on).
PERCEPTION_FIGURES = ("perception", "bce", "dice", "target_iou", "distractor_iou")

if TYPE_CHECKING:
    from sb3_avt.distill.ray_workers import RaySamplers

#: ``evaluate(student_policy, steps) -> figures``, called every ``eval_every`` collected steps.
EvaluateHook = Callable[[VisualTrackerPolicy, int], dict[str, float]]


class InProcessSampler:
    """One :class:`DaggerSampler` in the learner's process, acting with the learner's own student.

    Args:
        sampler: the sampler (its student is the learner's policy: every update is seen at once).
        steps: the learner's collected-steps count, read for beta before each collection.
    """

    def __init__(self, sampler: DaggerSampler, steps: Callable[[], int]) -> None:
        self.sampler = sampler
        self.steps = steps

    def publish(self, params: Any, beta_step: int) -> None:
        """Nothing to copy: the student is shared."""

    def get(self, timeout: float) -> list[Episode]:
        """Step the games until an episode ends (``timeout`` is ignored)."""
        self.sampler.beta_step = self.steps()
        with th.no_grad():
            return self.sampler.collect(min_episodes=1)

    def get_nowait(self) -> list[Episode]:
        return []

    def close(self) -> None:
        self.sampler.close()


class DaggerTrainer(StageTrainer):
    """The distillation stage; ``run()`` collects ``total_steps`` and returns the student's pool entry.

    Args:
        config: the resolved :class:`DistillConfig`.
        resume: continue the run in ``run_dir`` (``ValueError`` if there is none).
        progress: show a progress bar.
        log: called with the figures of every log line (e.g. wandb's ``log``).
        evaluate: the evaluation hook (see :data:`EvaluateHook`), every ``eval_every`` steps.
        start_method: multiprocessing context of the sampler processes.

    Raises:
        ZooError: no pool, no teacher, a teacher or opponents of other spaces, an empty pool.
        ValueError: a bad config, ``resume`` without a run or a run without ``resume``.
    """

    def __init__(
        self,
        config: DistillConfig,
        resume: bool = False,
        progress: bool = True,
        log: Callable[[dict], None] | None = None,
        evaluate: EvaluateHook | None = None,
        start_method: str = "spawn",
    ) -> None:
        self.evaluate = evaluate
        self.start_method = start_method
        configure_torch(config.threads)  # the teacher is loaded before the run opens
        keep_freed_memory()  # the learner's update no longer faults its temporaries in afresh (issue 38)
        # Inputs first: nothing is sampled, written or spawned before they pass.
        self.pool = Zoo.open(config.zoo)
        self.pool.verify(expect=game_spaces())  # a bad entry fails here, not when a game draws it mid-run
        self.teacher = teacher_entry(self.pool, config.teacher_step)
        load_teacher(self.pool, self.teacher)
        check_pool(self.pool, config)
        self.device = resolve_device(config.learner.device)
        if config.sampler.backend == "ray":
            from sb3_avt.distill.ray_workers import import_ray

            import_ray()  # not installed: one clear line before anything is written
        fresh = {"steps": 0, "updates": 0, "episodes": 0, "teacher_step": self.teacher.step}
        start = None if resume else make_student(config, self.device)
        if start is not None and config.init_student is not None:
            # before the run folder exists: a wrong step or shape writes nothing
            init_from_student(start, self.pool, config.init_student)
        super().__init__(
            config,
            config.run_dir,
            resume,
            progress,
            log,
            fresh=fresh,
            what="distillation",
            budget_keys=("total_steps",),
        )
        self.checkpoints = Zoo.create(self.run_dir / "checkpoint")
        lr = config.learner
        if resume:
            self.model = self.checkpoints.load(
                checkpoint_entry(self.checkpoints, self.state, "tracker"),
                device=self.device,
                learning_rate=lr.learning_rate,
            )
            set_learning_rate(self.model.policy, lr.learning_rate)
        else:
            self.model = start
            save_run_info(self.run_dir, config, config.seed)
        self.student: VisualTrackerPolicy = self.model.policy  # type: ignore[assignment]
        self.learner = make_learner(self.student, lr)
        if resume and self.learner.perception is not None and self._perception_path.exists():
            self.learner.perception.load_state_dict(th.load(self._perception_path, weights_only=True))
        self.learner.updates = int(self.state["updates"])
        self.buffer = EpisodeBuffer(lr.buffer_episodes, lr.window)
        self.rng = np.random.default_rng([config.seed, int(self.state["steps"])])
        self.writer = SummaryWriter(str(self.run_dir / "tb"))
        self._recent: list[dict[str, Any]] = []
        self._last: dict[str, float] = {}
        self._clock = (time.perf_counter(), self.steps)
        if not resume:
            self._checkpoint()

    # -- bookkeeping ------------------------------------------------------------------------------
    @property
    def steps(self) -> int:
        return int(self.state["steps"])

    def _checkpoint(self) -> None:
        self.state["updates"] = self.learner.updates
        self.model.num_timesteps = self.steps
        save_run_checkpoint(self.checkpoints, {"tracker": self.model}, self.steps, self.state, self.run_dir)
        if self.learner.perception is not None:  # the training-only head: kept for resume, never shipped
            th.save(self.learner.perception.state_dict(), self._perception_path)

    @property
    def _perception_path(self) -> Path:
        return self.run_dir / "perception_head.pt"

    def checkpoint(self) -> None:
        """Save the student, its optimizer and the counters now, so ``resume=True`` continues from here."""
        self._checkpoint()

    def _emit(self, figures: dict[str, float]) -> None:
        for key, value in figures.items():
            self.writer.add_scalar(key, value, self.steps)
        if self.log is not None:
            self.log({**figures, "steps": self.steps})

    def _ingest(self, episode: Episode, bar: tqdm) -> None:
        before = self.steps
        self.buffer.add(episode)
        self.state["steps"] = before + episode.length
        self.state["episodes"] += 1
        self._recent = (self._recent + [episode.info])[-20:]
        bar.update(episode.length)
        self._emit({f"episode/{k}": float(v) for k, v in episode.info.items() if k not in ("sampler", "pid")})
        # The same figures per kind of opponents, so that pool and navigator games can be told apart.
        kind = "episode_navigator" if episode.info.get("navigator") else "episode_pool"
        self._emit(
            {
                f"{kind}/{k}": float(episode.info[k])
                for k in ("return", "success", "length")
                if k in episode.info
            }
        )
        c = self.config
        if self.steps // c.checkpoint_every > before // c.checkpoint_every:
            self._checkpoint()
        if self.evaluate is not None and c.eval_every and self.steps // c.eval_every > before // c.eval_every:
            figures = self.evaluate(self.student, self.steps)
            self._emit({f"eval/{k}": float(v) for k, v in figures.items() if isinstance(v, int | float)})

    def _can_update(self) -> bool:
        lr = self.config.learner
        ready = len(self.buffer) >= max(1, lr.learning_starts)
        return ready and self.learner.updates < lr.max_updates_per_step * self.steps

    def _behind(self) -> bool:
        return self.learner.updates < self.config.learner.min_updates_per_step * self.steps

    def _update(self, source: Any) -> None:
        batch = self.buffer.sample(self.config.learner.batch_size, self.rng)
        figures = self.learner.update(batch, self.rng)
        updates = self.learner.updates
        refresh = self.config.learner.refresh_every
        if refresh and updates % refresh == 0:
            started = time.perf_counter()
            frames = self.learner.refresh_states(self.buffer)
            self._emit(
                {"train/refresh_s": time.perf_counter() - started, "train/refresh_frames": float(frames)}
            )
        if source is not None and updates % self.config.sampler.publish_every == 0:
            params = None if isinstance(source, InProcessSampler) else state_dict_to_numpy(self.student)
            source.publish(params, self.steps)
        if updates % self.config.log_every == 0:
            self._last = {
                "train/kl": figures["kl"],
                "train/grad_norm": figures["grad_norm"],
                "train/updates": float(updates),
                "train/updates_per_step": updates / max(self.steps, 1),
                "buffer/episodes": float(len(self.buffer)),
                "buffer/memory_mb": self.buffer.memory_bytes() / 2**20,
                "time/steps_per_s": (self.steps - self._clock[1])
                / max(time.perf_counter() - self._clock[0], 1e-9),
                **{f"train/{k}": figures[k] for k in PERCEPTION_FIGURES if k in figures},
            }
            self._emit(self._last)

    # -- running ----------------------------------------------------------------------------------
    def _source(self) -> InProcessSampler | SamplerProcesses | RaySamplers:
        c = self.config.at_step(self.steps)  # the curriculum's games at this step
        self._phase = self.config.phase(self.steps)
        self._emit({"curriculum/phase": float(self._phase)})
        seed = c.seed * 7919 + self.steps
        if c.sampler.num_samplers == 0:
            sampler = make_sampler(c, self.pool, self.teacher, self.student, seed, 0, self.device)
            return InProcessSampler(sampler, lambda: self.steps)
        if c.sampler.backend == "ray":
            from sb3_avt.distill.ray_workers import RaySamplers

            return RaySamplers(c, self.teacher.step, state_dict_to_numpy(self.student), self.steps, seed)
        return SamplerProcesses(
            c, self.teacher.step, state_dict_to_numpy(self.student), self.steps, seed, self.start_method
        )

    def _next_phase(self, source: Any) -> Any:
        """The samplers of the curriculum's next phase once one begins (the old ones closed; the
        buffer keeps their episodes), else ``source`` itself."""
        if self.config.phase(self.steps) == self._phase:
            return source
        source.close()
        return self._source()

    def run(self) -> Entry:
        """Collect and train until ``total_steps``; returns the student's new pool entry."""
        total = self.config.total_steps
        bar = tqdm(
            total=total,
            initial=self.steps,
            desc="distill",
            unit="step",
            disable=not self.progress,
            dynamic_ncols=True,
        )
        self._clock = (time.perf_counter(), self.steps)
        source = self._source() if self.steps < total else None
        try:
            while self.steps < total:
                assert source is not None
                source = self._next_phase(source)
                if not self._behind():
                    for episode in source.get_nowait():
                        self._ingest(episode, bar)
                if self._can_update():
                    self._update(source)
                    bar.set_postfix(kl=f"{self._last.get('train/kl', float('nan')):.3f}", refresh=False)
                else:
                    for episode in source.get(timeout=1.0):
                        self._ingest(episode, bar)
            if source is not None:
                source.close()
                source = None
            # Train on the last episodes as much as the ratio allows. With a learner slower than the
            # samplers (a CPU learner sits at the minimum ratio) this tail is up to (max - min) *
            # total_steps updates, longer than the collection itself; it checkpoints at the
            # collection's pace in updates, since an interruption loses the buffer (a resumed run
            # starts it empty and so skips what is left of the tail).
            every = max(1, round(self.config.checkpoint_every * self.config.learner.max_updates_per_step))
            while self._can_update():
                self._update(None)
                if self.learner.updates % every == 0:
                    self._checkpoint()
        finally:
            if source is not None:
                source.close()
            bar.close()
        self._checkpoint()
        self.writer.flush()
        return self._add_to_pool()

    def _add_to_pool(self) -> Entry:
        # Never replace an entry of another run (a meta tracker, a snapshot, another run's student).
        out = self.pool if self.config.out_zoo is None else Zoo.create(self.config.out_zoo)
        step = out.free_step("tracker", self.teacher.step + self.steps, self.run_id)
        recent = self._recent
        metrics: dict[str, Any] = {
            "student": True,
            "ablations": list(self.config.ablations),
            "teacher_step": self.teacher.step,
            "teacher_pool": Path(self.config.zoo).as_posix(),
            "init_student": self.config.init_student,
            "distill_steps": self.steps,
            "updates": self.learner.updates,
            "recent_kl": self._last.get("train/kl"),
        }
        for key in ("return", "success", "length"):
            values = [r[key] for r in recent if key in r]
            metrics[f"recent_{key}"] = float(np.mean(values)) if values else None
        return out.add(
            "tracker",
            self.model,
            step,
            metrics=metrics,
            config=to_dict(self.config),
            optimizer=False,
            run=self.run_id,
        )

    def close(self) -> None:
        self.writer.close()


def make_evaluator(config: DistillConfig) -> EvaluateHook:
    """An :data:`EvaluateHook` that runs ``config.eval_setting`` for ``eval_episodes`` episodes.

    ``meta-x`` settings take the pool's latest target and distractor snapshots as opponents.
    Returns AR, EL and SR of the student (actions sampled, as the SPEC evaluates).
    """
    from sb3_avt.measure.runner import Setting, evaluate

    setting = Setting.parse(config.eval_setting)
    env_kwargs = {
        "scene": config.game.scene,
        "observation": "both",
        "image_size": config.game.image_size,
        "max_steps": config.game.max_steps,
        "renderer": config.game.renderer,
    }

    def hook(policy: VisualTrackerPolicy, steps: int) -> dict[str, float]:
        opponents = None
        if setting.kind == "meta":
            zoo = Zoo.open(config.zoo)
            roles = ["target"] + (["distractor"] if setting.num_distractors else [])
            opponents = {r: zoo.load_policy(zoo.latest(r)) for r in roles}
        result = evaluate(
            policy,
            setting,
            config.eval_episodes,
            seed=10**6 + steps,
            opponents=opponents,
            env_kwargs=env_kwargs,
            progress=False,
        )
        return {k: result.summary[k] for k in ("AR", "EL", "SR")}

    return hook
