"""Adversarial testing (SPEC section 6): a frozen tracker against target and distractors that learn to beat it.

The target and the distractors start from the pool's latest meta policies (parameters only, through
the zoo) and learn with RecurrentPPO in alternating phases, as in self-play: during a target phase
the distractors act with their current policy, and the other way round. The tracker is never
updated; it may read the grounded state (the meta tracker, the privileged follower) or images (a
visual student or baseline: the game then renders the tracker's camera, while the adversaries
keep learning from the grounded state).

The curve: before learning and after every ``eval_every`` learning interactions, the tracker plays
``eval_episodes`` episodes against the adversaries as they are then (learning paused; the same
episode seeds at every point, so points differ by the adversaries only), each game a fixed quota
of episodes. Why not average the episodes that happen to end during learning (they are kept too,
as ``train_*``): within a window of interactions short episodes, i.e. the tracker's failures, end
more often than long ones, and the episodes cut off when a phase restarts the games are the long
ones, so that average is biased low and not comparable with the point at interaction 0.

The curves of several seeds (:class:`AdversarialCurve`) are put on one grid and averaged with the
standard error of the mean over seeds (:func:`aggregate`, in :mod:`sb3_avt.adversarial.curves`,
re-exported here); :func:`sb3_avt.reporting.adversarial_readme.plot_adversarial` draws them.

Example:
    >>> config = AdversarialConfig.from_preset("quick")
    >>> zoo = Zoo.open("zoo/meta")
    >>> curves = run_seeds(lambda seed: sb3_tracker(zoo, meta_tracker_entry(zoo)), zoo, config)  # doctest: +SKIP
    >>> summary = aggregate(curves, curve_grid(config.interactions, config.eval_every))  # doctest: +SKIP
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict
from typing import Any

from stable_baselines3.common.utils import set_random_seed
from tqdm.auto import tqdm

from sb3_avt.adversarial.config import ADVERSARIES, AdversarialConfig
from sb3_avt.adversarial.curves import (
    AdversarialCurve,
    CurveSummary,
    aggregate,
    bin_curve,
    curve_grid,
    mean_sem,
)
from sb3_avt.common.actors import Actor, SB3Actor
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.envs.observations import TrackerView
from sb3_avt.evaluation.batched import evaluate_batched
from sb3_avt.pool.zoo import Entry, Zoo, ZooError
from sb3_avt.selfplay.algorithm import SelfPlayPPO
from sb3_avt.selfplay.callbacks import phase_callbacks
from sb3_avt.selfplay.normalize import ReturnNormalizer
from sb3_avt.selfplay.vec_env import FixedOpponents, SelfPlayVecEnv


class _OnePerAgent:
    """An actor that gives every agent its own instance of another actor, made afresh at each reset.

    For actors whose ``reset`` forgets every agent (the privileged follower), so that a game
    starting an episode does not clear the memory of the tracker in the other games.
    """

    def __init__(self, make: Callable[[], Actor]) -> None:
        self.make = make
        self._actors: dict[str, Actor] = {}

    def reset(self, agents: Sequence[str]) -> None:
        for a in agents:
            actor = self._actors[a] = self.make()
            actor.reset([a])

    def forget(self, agents: Sequence[str]) -> None:
        for a in agents:
            self._actors.pop(a, None)

    def act(self, observations: Mapping[str, Any]) -> dict[str, int]:
        out = {}
        for a, obs in observations.items():
            if a not in self._actors:
                self.reset([a])
            out.update(self._actors[a].act({a: obs}))
        return out


def one_per_agent(make: Callable[[], Actor]) -> Actor:
    """An actor that runs a separate ``make()`` per agent (for actors whose ``reset`` forgets everyone)."""
    return _OnePerAgent(make)


def _initial_entries(zoo: Zoo, roles: Sequence[str]) -> dict[str, Entry]:
    """The pool's latest snapshot of each of ``roles`` (the meta policies the adversaries start from)."""
    missing = [r for r in roles if not zoo.entries(r)]
    if missing:
        raise ZooError(
            f"pool {zoo.root} has no {' and no '.join(repr(r) for r in missing)} snapshot: adversarial "
            "testing starts the target and distractors from the meta policies (python -m sb3_avt.train_meta)"
        )
    return {role: zoo.latest(role) for role in roles}


class AdversarialTest:
    """One seed: the frozen ``tracker`` against a target and distractors learning to beat it.

    Args:
        tracker: drives the tracker of every game; never trained (an actor only acts).
        zoo: the pool whose latest target and distractor snapshots the adversaries start from.
        config: the test's settings.
        seed: seeds the games, the adversaries' networks and sampling.
        view: what the tracker reads (the state, its image or both; range readings for a meta
            tracker trained with them).

    Attributes:
        models: the learning target and distractor models (``SelfPlayPPO``).
        curve: the seed's :class:`AdversarialCurve`, filled by :meth:`run`.
    """

    def __init__(
        self,
        tracker: Actor,
        zoo: Zoo,
        config: AdversarialConfig,
        seed: int = 0,
        view: TrackerView = TrackerView(),
    ) -> None:
        if not isinstance(view, TrackerView):
            raise TypeError(f"view must be a TrackerView, got {type(view).__name__}")
        if not isinstance(tracker, Actor):
            raise TypeError(f"tracker must be an Actor (reset/act), got {type(tracker).__name__}")
        self.tracker = tracker
        self.zoo = zoo
        self.config = config
        self.seed = seed
        configure_torch(config.threads)
        set_random_seed(seed)
        # Both adversaries need a model (a role that does not learn still acts); no distractors, no model.
        roles = ADVERSARIES if config.num_distractors else ("target",)
        entries = _initial_entries(zoo, roles)
        self.game = config.env_config(view)
        self.envs: dict[str, SelfPlayVecEnv] = {}
        self.models: dict[str, SelfPlayPPO] = {}
        try:
            for k, role in enumerate(roles):
                ppo = getattr(config, role)
                env = SelfPlayVecEnv(
                    self.game,
                    role,
                    FixedOpponents({}),
                    num_games=config.num_games,
                    seed=seed * 1000 + k,
                    normalizer=ReturnNormalizer(gamma=ppo.gamma) if config.normalize_reward else None,
                )
                env.keep_records = True
                self.envs[role] = env
                self.models[role] = zoo.load(
                    entries[role],
                    env=env,
                    load_optimizer=False,
                    seed=seed * 1000 + 10 + k,
                    tensorboard_log=None,
                    verbose=0,
                    **asdict(ppo),
                )
        except BaseException:
            self.close()
            raise
        self.curve = AdversarialCurve(seed=seed, init={r: e.step for r, e in entries.items()})
        self._interactions = 0
        self._eval_s = 0.0
        self._seen: dict[str, list[int]] = {r: [0] * config.num_games for r in self.envs}

    def _opponents(self, learner: str) -> FixedOpponents:
        actors: dict[str, Actor] = {"tracker": self.tracker}
        actors.update({r: SB3Actor(m) for r, m in self.models.items() if r != learner})
        return FixedOpponents(actors)

    def _on_interactions(self, n: int) -> None:
        before = self._interactions
        self._interactions += n
        for role, env in self.envs.items():
            seen = self._seen[role]
            for g, records in enumerate(env.records):
                for record in records[seen[g] :]:
                    self.curve.train_interactions.append(self._interactions)
                    self.curve.train_returns.append(float(record.episode_return))
                seen[g] = len(records)
        every = self.config.eval_every
        if self._interactions // every > before // every and self._interactions < self.config.interactions:
            self._evaluate((self._interactions // every) * every)

    def _evaluate(self, point: int) -> None:
        """Play ``eval_episodes`` episodes against the adversaries as they are; record them at ``point``."""
        start = time.perf_counter()
        records = evaluate_batched(
            self.tracker,
            self.game,
            self.config.eval_episodes,
            opponents=self._opponents("tracker"),
            seed=self.seed * 1000 + 999,
            num_games=self.config.num_games,
            progress=False,
        )
        for record in records:
            self.curve.interactions.append(int(point))
            self.curve.returns.append(float(record.episode_return))
            self.curve.success.append(bool(record.success))
        self._eval_s += time.perf_counter() - start

    def run(self, bar: tqdm | None = None) -> AdversarialCurve:
        """Evaluate, then learn phase after phase until ``interactions``, evaluating every ``eval_every``.

        Returns:
            The seed's curve (also kept as :attr:`curve`).
        """
        config = self.config
        start = time.perf_counter()
        self._evaluate(0)
        phase = 0
        while self._interactions < config.interactions:
            role = config.order[phase % len(config.order)]
            budget = min(config.phase_interactions, config.interactions - self._interactions)
            if bar is not None:
                bar.set_postfix_str(f"seed {self.seed} [{role}]")
            env, model = self.envs[role], self.models[role]
            env.opponents = self._opponents(role)
            model._last_obs = None  # restart the games with this phase's opponents
            first = self._interactions
            model.learn(
                total_timesteps=10**12,
                callback=phase_callbacks(env, budget, self._on_interactions, bar),
                reset_num_timesteps=False,
                progress_bar=False,
            )
            self.curve.phases.append({"role": role, "start": first, "end": self._interactions})
            phase += 1
        self._evaluate(config.interactions)
        self.curve.eval_s = self._eval_s
        self.curve.wall_s = time.perf_counter() - start - self._eval_s
        return self.curve

    def close(self) -> None:
        for env in self.envs.values():
            env.close()


def run_seeds(
    make_tracker: Callable[[int], Actor],
    zoo: Zoo,
    config: AdversarialConfig,
    view: TrackerView = TrackerView(),
    progress: bool = True,
    desc: str = "adversarial test",
    on_curve: Callable[[AdversarialCurve], None] | None = None,
) -> list[AdversarialCurve]:
    """The adversarial test for every seed of ``config``, one curve per seed.

    Args:
        make_tracker: the frozen tracker's actor for a seed (called once per seed).
        zoo: the pool the adversaries start from.
        config: the test's settings.
        view: what the tracker reads (its image, range readings, ...).
        progress: show a progress bar over all seeds' interactions.
        desc: the progress bar's label.
        on_curve: called with each seed's curve as soon as it is done (e.g. to save it).
    """
    curves = []
    bar = tqdm(
        total=config.interactions * len(config.seeds),
        desc=desc,
        unit="step",
        disable=not progress,
        dynamic_ncols=True,
    )
    try:
        for seed in config.seeds:
            test = AdversarialTest(make_tracker(seed), zoo, config, seed, view)
            try:
                curve = test.run(bar)
            finally:
                test.close()
            curves.append(curve)
            if on_curve is not None:
                on_curve(curve)
    finally:
        bar.close()
    return curves


__all__ = [
    "ADVERSARIES",
    "AdversarialConfig",
    "AdversarialCurve",
    "AdversarialTest",
    "CurveSummary",
    "aggregate",
    "bin_curve",
    "curve_grid",
    "mean_sem",
    "one_per_agent",
    "run_seeds",
]
