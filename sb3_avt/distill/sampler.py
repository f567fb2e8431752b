"""The DAgger sampler: the student tracks in pool games, the teacher labels every step.

One :class:`DaggerSampler` steps ``G`` games of a :class:`~sb3_avt.selfplay.vec_env.SelfPlayVecEnv`
(``observation="both"``, tracker learner) whose target and distractors are a team drawn from the
pool at every episode start (the replayed multi-agent curriculum). At every step, for every game:

1. the teacher reads the grounded-state keys (``poses``, ``mask``, ``tracker_action``) with its own
   LSTM state, reset at episode starts, and gives its action probabilities (the label);
2. the student reads the image with its recurrent state (also reset at episode starts); at window
   boundaries (every ``window`` steps) the state going into the step is recorded;
3. the executed action is the teacher's sampled action with probability beta, else the student's
   sampled action (the SPEC: beta 0, the student acts); at beta exactly 1 (behaviour cloning) the
   student's forward pass is skipped altogether and its stored states are zeros (the learner's
   state refresh recomputes them);
4. the frame is compressed and the step recorded (with ``labels``, also the frame's per-pixel class
   map, ``TrackingParallelEnv.tracker_labels``, from the same render); when the episode ends it is
   returned whole.

All sampling uses the sampler's ``np.random.Generator``, so a sampler run twice with the same seed
and parameters collects the same episodes. :mod:`sb3_avt.distill.workers` runs samplers in their
own processes; ``num_samplers=0`` runs one inside the learner's process.
"""

from __future__ import annotations

import os
from dataclasses import replace
from typing import Any

import numpy as np
import torch as th
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

from sb3_avt.distill.beta import BetaSchedule, ConstantBeta
from sb3_avt.distill.buffer import Episode, compress_frame
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.models import load_teacher
from sb3_avt.envs.observations import TrackerView
from sb3_avt.policies.visual import VisualTrackerPolicy
from sb3_avt.pool.zoo import Entry, Zoo
from sb3_avt.selfplay.opponents import PoolOpponents
from sb3_avt.selfplay.vec_env import SelfPlayVecEnv


def sample_categorical(probs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One action per row of ``probs`` ``(N, A)``, by inverse CDF with ``rng``."""
    cdf = np.cumsum(probs, axis=1)
    u = rng.random((len(probs), 1)) * cdf[:, -1:]
    return np.minimum((cdf <= u).sum(axis=1), probs.shape[1] - 1)


class _Recorder:
    """The steps of one game's current episode."""

    def __init__(self) -> None:
        self.frames: list[bytes] = []
        self.probs: list[np.ndarray] = []
        self.actions: list[int] = []
        self.student_actions: list[int] = []
        self.labels: list[bytes] = []
        self.states: list[np.ndarray] = []
        self.betas: list[float] = []

    def __len__(self) -> int:
        return len(self.frames)


class DaggerSampler:
    """Collects teacher-labelled episodes with the student acting (in this process).

    Args:
        env: the games; a ``SelfPlayVecEnv`` with learner ``"tracker"`` and ``observation="both"``.
        student: the student policy (shared with the learner in-process, a copy in a worker).
        teacher: the meta tracker, a recurrent policy on the grounded state.
        beta: the mixing schedule, evaluated at :attr:`beta_step`.
        window: stride of the stored student states (the learner's window length).
        rng: the only source of randomness of actions and beta coins.
        compress_level: zlib level of the frames.
        state_dtype: dtype of the stored states (float16 halves their memory).
        sampler_id: written into every episode's ``info``.
        labels: also record every frame's label map (training data for the learner only).

    Raises:
        ValueError: the env is not a tracker env with images and grounded state.
    """

    def __init__(
        self,
        env: SelfPlayVecEnv,
        student: VisualTrackerPolicy,
        teacher: RecurrentActorCriticPolicy,
        beta: BetaSchedule | None = None,
        window: int = 25,
        rng: np.random.Generator | None = None,
        compress_level: int = 1,
        state_dtype: np.dtype | type = np.float16,
        sampler_id: int = 0,
        labels: bool = False,
    ) -> None:
        if env.learner != "tracker" or env.config.observation != "both":
            raise ValueError(
                f"the sampler needs tracker games with observation='both', got learner={env.learner!r}, "
                f"observation={env.config.observation!r}"
            )
        if window < 1:
            raise ValueError(f"window={window!r} invalid; valid: a positive int")
        self.env = env
        self.student = student
        self.teacher = teacher
        self._teacher_keys = tuple(teacher.observation_space.spaces)  # STATE_KEYS [+ "ranges", "motion"]
        self.beta = beta if beta is not None else ConstantBeta(0.0)
        self.window = window
        self.rng = rng if rng is not None else np.random.default_rng()
        self.compress_level = compress_level
        self.state_dtype = np.dtype(state_dtype)
        self.sampler_id = sampler_id
        self.labels = labels
        for game in env.games:  # the segmentation then comes with each view's render
            game.record_labels = labels
        #: The step the beta schedule is evaluated at (the learner's collected steps, when published).
        #: The learner counts whole episodes it has taken in, so this lags the steps really collected
        #: by the episodes still running (up to games x max_steps): the schedule runs that late.
        self.beta_step = 0
        #: Env steps this sampler has taken (all games).
        self.steps = 0
        self.env.keep_records = True
        self._obs: dict[str, np.ndarray] | None = None

    # -- state ------------------------------------------------------------------------------------
    def _zero_states(self, policy: Any, n: int) -> tuple[th.Tensor, th.Tensor]:
        size = policy.lstm_actor.hidden_size
        zeros = th.zeros(policy.lstm_actor.num_layers, n, size, device=policy.device)
        return zeros, zeros.clone()

    def reset(self) -> None:
        """Start fresh episodes in every game (also done by the first :meth:`collect` call)."""
        n = self.env.num_envs
        self._obs = self.env.reset()
        self._starts = np.ones(n, dtype=bool)
        self._student_states = self._zero_states(self.student, n)
        self._teacher_states = self._zero_states(self.teacher, n)
        self._recorders = [_Recorder() for _ in range(n)]

    # -- stepping ---------------------------------------------------------------------------------
    @th.no_grad()
    def _probs(self, policy: Any, obs: dict[str, np.ndarray], states: Any) -> tuple[np.ndarray, Any]:
        obs_tensor, _ = policy.obs_to_tensor(obs)
        starts = th.as_tensor(self._starts, dtype=th.float32, device=policy.device)
        distribution, new_states = policy.get_distribution(obs_tensor, states, starts)
        return distribution.distribution.probs.cpu().numpy().astype(np.float64), new_states

    def step(self) -> list[Episode]:
        """Step every game once; returns the episodes that ended at this step."""
        if self._obs is None:
            self.reset()
        obs = self._obs
        assert obs is not None
        n = self.env.num_envs
        teacher_probs, self._teacher_states = self._probs(
            self.teacher, {k: obs[k] for k in self._teacher_keys}, self._teacher_states
        )
        beta = float(self.beta(self.beta_step))
        teacher_actions = sample_categorical(teacher_probs, self.rng)
        boundary = [len(r) % self.window == 0 for r in self._recorders]
        if beta >= 1.0:
            # Behaviour cloning: the teacher drives every game, so the student's forward pass is
            # skipped (its state stays as it was, zeros from the episode start); the stored states
            # are then zeros, which the learner's state refresh replaces (``learner.refresh_every``).
            if any(boundary):
                h, _ = self._student_states
                entering = np.zeros((n, 2, h.shape[-1]), dtype=np.float32)
            student_actions = teacher_actions
            actions = teacher_actions
        else:
            if any(boundary):
                h, c = self._student_states
                keep = th.as_tensor(~self._starts, dtype=h.dtype, device=h.device).view(1, n, 1)
                entering = th.stack([(keep * h)[0], (keep * c)[0]], dim=1).cpu().numpy()  # (n, 2, hidden)
            student_probs, self._student_states = self._probs(
                self.student, {"image": obs["image"]}, self._student_states
            )
            student_actions = sample_categorical(student_probs, self.rng)
            from_teacher = self.rng.random(n) < beta
            actions = np.where(from_teacher, teacher_actions, student_actions)
        for g, rec in enumerate(self._recorders):
            rec.frames.append(compress_frame(obs["image"][g], self.compress_level))
            if self.labels:  # the game still shows the frame in obs: it is stepped below
                rec.labels.append(compress_frame(self.env.games[g].tracker_labels(), self.compress_level))
            rec.probs.append(teacher_probs[g].astype(np.float32))
            rec.actions.append(int(actions[g]))
            rec.student_actions.append(int(student_actions[g]))
            rec.betas.append(beta)
            if boundary[g]:
                rec.states.append(entering[g].astype(self.state_dtype))
        self._obs, _, dones, _ = self.env.step(actions)
        self.steps += n
        finished = [self._finish(g) for g in np.flatnonzero(dones)]
        self._starts = np.asarray(dones, dtype=bool).copy()
        return finished

    def collect(self, min_episodes: int = 1, max_steps: int | None = None) -> list[Episode]:
        """Step until ``min_episodes`` episodes have ended (or ``max_steps`` game steps were taken)."""
        episodes: list[Episode] = []
        taken = 0
        while len(episodes) < min_episodes and (max_steps is None or taken < max_steps):
            episodes += self.step()
            taken += 1
        return episodes

    def _finish(self, g: int) -> Episode:
        rec = self._recorders[g]
        self._recorders[g] = _Recorder()
        records = self.env.records[g]
        record = records.pop() if records else None
        records.clear()
        length = len(rec)
        starts = np.zeros(length, dtype=bool)
        starts[0] = True
        info: dict[str, Any] = {
            "sampler": self.sampler_id,
            "pid": os.getpid(),
            "length": length,
            "beta": float(np.mean(rec.betas)),
            "student_action_share": float(np.mean(np.array(rec.actions) == np.array(rec.student_actions))),
            "navigator": float(g >= self.env.num_envs - self.env.scripted_games),
        }
        if record is not None:
            info.update(
                {
                    "return": record.episode_return,
                    "success": float(record.success),
                    "distractors_in_view": record.distractors_in_view,
                }
            )
        return Episode(
            frames=rec.frames,
            frame_shape=tuple(self.env.observation_space["image"].shape),  # type: ignore[index]
            teacher_probs=np.stack(rec.probs),
            actions=np.array(rec.actions, dtype=np.int8),
            student_actions=np.array(rec.student_actions, dtype=np.int8),
            episode_starts=starts,
            states=np.stack(rec.states),
            window=self.window,
            info=info,
            labels=rec.labels if self.labels else None,
        )

    def close(self) -> None:
        self.env.close()


def make_sampler(
    config: DistillConfig,
    zoo: Zoo,
    teacher: Entry,
    student: VisualTrackerPolicy,
    seed: int,
    sampler_id: int = 0,
    device: th.device | str = "cpu",
) -> DaggerSampler:
    """A sampler of ``config``'s games: pool teams drawn per episode, the ``teacher`` entry labelling.

    Args:
        config: the stage's config (games, pool strategy, beta, window, compression).
        zoo: the pool (teacher and opponents).
        teacher: the teacher's entry (see :func:`~sb3_avt.distill.models.teacher_entry`).
        student: the policy that acts.
        seed: seeds the games, the pool draws and the sampler's generator.
        sampler_id: written into the episodes' ``info``.
        device: where the teacher runs (the student stays where it is).
    """
    teacher_policy = load_teacher(zoo, teacher, device)
    space = teacher_policy.observation_space  # the games give what it reads
    env = SelfPlayVecEnv(
        replace(config.game.env_config(), **TrackerView.of(space).all_readings()),
        "tracker",
        PoolOpponents(zoo, config.sampler.strategy),
        num_games=config.sampler.games_per_sampler,
        seed=seed,
        scripted_games=config.sampler.navigator_games,
    )
    return DaggerSampler(
        env,
        student,
        teacher_policy,
        beta=config.beta_schedule(),
        window=config.learner.window,
        rng=np.random.default_rng([seed, sampler_id]),
        compress_level=config.learner.compress_level,
        sampler_id=sampler_id,
        labels=config.learner.labels,
    )
