"""The self-play VecEnv on Ray actors (``selfplay.backend: ray``): the games on any node of a cluster.

:class:`RaySelfPlayVecEnv` is an SB3 ``VecEnv`` with the interface of
:class:`~sb3_avt.selfplay.vec_env.SelfPlayVecEnv` that the trainers use (``opponents``,
``num_games``, ``episode_stats``), so ``RecurrentPPO.learn`` runs unchanged:

- ``num_actors`` Ray actors (one CPU each) each hold a ``SelfPlayVecEnv`` of ``games_per_actor``
  games with their opponents and its batched snapshot bank; a step sends each actor its slice of
  the actions and gathers the results with one ``ray.get``, so the actors step in parallel;
- the opponents are sent as a serialisable spec (:func:`opponent_spec`) whenever the trainer sets
  ``opponents`` (a phase change): pool opponents as the pool's path and strategy (the pool must be
  on a path every node sees), frozen SB3 models as plain data (:mod:`sb3_avt.pool.portable`);
- the learner's return normalisation runs here, on the learner's side, over all games at once, as
  in the local VecEnv.

Seeding: actor ``k`` seeds its games' episode draws with ``seed + k``; its trajectories are those
of a local ``SelfPlayVecEnv(seed=seed + k, num_games=games_per_actor)`` given the same actions and
deterministic opponents (``tests/test_ray_selfplay.py``). A local backend with ``num_actors x
games_per_actor`` games draws all its games' episodes from one generator instead, so the two
backends play different (equally distributed) episodes.

``ray`` is an optional dependency (``pip install 'sb3_avt[ray]'``). Without ``ray_address`` (or
Ray's ``RAY_ADDRESS``) a local Ray instance is started and shut down with :meth:`close`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.vec_env import VecEnv

from sb3_avt.common.actors import SB3Actor
from sb3_avt.common.ray_setup import import_ray, start_ray
from sb3_avt.common.validate import is_positive_int
from sb3_avt.envs.config import EnvConfig
from sb3_avt.pool.portable import policy_from_message, policy_message
from sb3_avt.pool.zoo import Zoo
from sb3_avt.selfplay.normalize import ReturnNormalizer
from sb3_avt.selfplay.opponents import PoolOpponents
from sb3_avt.selfplay.vec_env import FixedOpponents, OpponentSource, SelfPlayVecEnv

__all__ = ["RaySelfPlayVecEnv", "build_opponents", "opponent_spec"]


def opponent_spec(opponents: OpponentSource) -> dict[str, Any]:
    """The opponents as plain data: ``{"kind": "pool", ...}`` or ``{"kind": "fixed", "actors": ...}``.

    Raises:
        ValueError: opponents of another kind, or a fixed actor that is not an SB3 model (the Ray
            backend sends models and pools; write others as an :class:`OpponentSource` run locally).
    """
    if isinstance(opponents, PoolOpponents):
        if opponents.fixed:
            raise ValueError("the Ray backend sends pool opponents without fixed actors")
        return {
            "kind": "pool",
            "zoo": str(opponents.zoo.root),
            "strategy": opponents.strategy,
            "deterministic": opponents.deterministic,
            "batched": opponents.batched,
        }
    if isinstance(opponents, FixedOpponents):
        actors = {}
        for role, actor in opponents.actors.items():
            model = getattr(actor, "model", None)
            if not isinstance(actor, SB3Actor) or not hasattr(model, "policy_class"):
                raise ValueError(
                    f"the Ray backend sends SB3 models as opponents; role {role!r} is a {type(actor).__name__}"
                )
            actors[role] = {"policy": policy_message(model), "deterministic": actor.deterministic}
        return {"kind": "fixed", "actors": actors}
    raise ValueError(f"the Ray backend sends pool or fixed opponents, got a {type(opponents).__name__}")


def build_opponents(spec: dict[str, Any]) -> OpponentSource:
    """The opponents of an :func:`opponent_spec` (in an actor)."""
    if spec["kind"] == "pool":
        return PoolOpponents(
            Zoo.open(spec["zoo"]),
            spec["strategy"],
            deterministic=spec["deterministic"],
            batched=spec["batched"],
        )
    return FixedOpponents(
        {
            role: SB3Actor(policy_from_message(a["policy"]), deterministic=a["deterministic"])
            for role, a in spec["actors"].items()
        }
    )


class GamesActor:
    """One actor's games: a local ``SelfPlayVecEnv`` (wrapped by ``ray.remote`` in the VecEnv)."""

    def __init__(
        self, config: EnvConfig, learner: str, games: int, seed: int, threads: int, scripted_games: int = 0
    ) -> None:
        from sb3_avt.common.torch_setup import configure_torch

        configure_torch(threads)
        th.manual_seed(seed)  # the opponents' sampled actions
        self.env = SelfPlayVecEnv(
            config, learner, FixedOpponents({}), num_games=games, seed=seed, scripted_games=scripted_games
        )

    def set_opponents(self, spec: dict[str, Any]) -> bool:
        self.env.opponents = build_opponents(spec)
        return True

    def reset(self, seed: int | None) -> Any:
        if seed is not None:
            self.env.seed(seed)
        return self.env.reset()

    def step(self, actions: np.ndarray) -> tuple[Any, ...]:
        valid = self.env._valid()  # before the step, as the local VecEnv's normaliser sees it
        obs, rewards, dones, infos = self.env.step(actions)
        finished = int(sum(dones[:: len(self.env.slot_agents)]))
        stats = list(self.env.episode_stats)[-finished:] if finished else []
        return obs, rewards, dones, infos, valid, stats

    def call(self, what: str, name: str, indices: list[int], args: tuple, kwargs: dict) -> list[Any]:
        if what == "get":
            return self.env.get_attr(name, indices)
        if what == "set":
            self.env.set_attr(name, args[0], indices)
            return []
        return self.env.env_method(name, *args, indices=indices, **kwargs)

    def close(self) -> None:
        self.env.close()


class RaySelfPlayVecEnv(VecEnv):
    """``num_actors x games_per_actor`` games seen by one learner role, on Ray actors.

    Args:
        config: the game (as :class:`~sb3_avt.selfplay.vec_env.SelfPlayVecEnv`'s).
        learner: ``"tracker"``, ``"target"`` or ``"distractor"``.
        opponents: the first opponents (sent as a spec; set ``opponents`` again at a phase change).
        num_actors: Ray actors, one CPU each.
        games_per_actor: games each actor steps side by side.
        seed: actor ``k`` seeds its games with ``seed + k``.
        normalizer: the learner's running reward normaliser, applied here.
        stats_window: how many finished episodes ``episode_stats`` keeps.
        ray_address: the cluster to join (``None``: ``RAY_ADDRESS``, else a local instance).
        threads: torch threads per actor.
        num_cpus: CPUs each actor reserves (self-play holds three learners' games, one stepping at a
            time, and reserves a third each).
        scripted_games: how many of all the games, the last ones as in the local VecEnv (so the
            later actors hold them), have their target and distractors on the scripted walkers
            (the tracker learner's fine-tuning, ``finetune.navigator_games``).
    """

    def __init__(
        self,
        config: EnvConfig,
        learner: str,
        opponents: OpponentSource,
        num_actors: int = 2,
        games_per_actor: int = 4,
        seed: int = 0,
        normalizer: ReturnNormalizer | None = None,
        stats_window: int = 100,
        ray_address: str | None = None,
        threads: int = 1,
        num_cpus: float = 1.0,
        scripted_games: int = 0,
    ) -> None:
        for name, value in (("num_actors", num_actors), ("games_per_actor", games_per_actor)):
            if not is_positive_int(value):
                raise ValueError(f"{name}={value!r} invalid; valid: a positive int")
        total = num_actors * games_per_actor
        SelfPlayVecEnv.check_scripted(scripted_games, total, learner)
        probe = SelfPlayVecEnv(config, learner, FixedOpponents({}), num_games=1, seed=seed)  # validates
        try:
            observation_space, action_space = probe.observation_space, probe.action_space
            self.slots = len(probe.slot_agents)
        finally:
            probe.close()
        self.ray = import_ray("selfplay.backend=ray")
        self._started = start_ray(self.ray, ray_address)
        remote = self.ray.remote(num_cpus=num_cpus)(GamesActor)
        first = total - scripted_games  # the index of the first scripted game
        self.actors = [
            remote.remote(
                config,
                learner,
                games_per_actor,
                seed + k,
                threads,
                min(games_per_actor, max(0, (k + 1) * games_per_actor - first)),
            )
            for k in range(num_actors)
        ]
        self.learner = learner
        self.scripted_games = scripted_games
        self.num_games = total
        self.per_actor = games_per_actor * self.slots
        self.normalizer = normalizer
        self.episode_stats: deque[dict[str, float]] = deque(maxlen=stats_window)
        self._opponents = opponents
        self._actions: np.ndarray | None = None
        super().__init__(num_actors * self.per_actor, observation_space, action_space)
        self.opponents = opponents

    # -- opponents ---------------------------------------------------------------------------------
    @property
    def opponents(self) -> OpponentSource:
        """The opponents the actors play with; setting it sends them to every actor."""
        return self._opponents

    @opponents.setter
    def opponents(self, opponents: OpponentSource) -> None:
        spec = self.ray.put(opponent_spec(opponents))
        self.ray.get([a.set_opponents.remote(spec) for a in self.actors])
        self._opponents = opponents

    # -- VecEnv API --------------------------------------------------------------------------------
    def _join(self, parts: Sequence[Any]) -> Any:
        if isinstance(parts[0], dict):
            return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        return np.concatenate(parts)

    def reset(self) -> Any:
        seeds = [None if self._seeds[0] is None else self._seeds[0] + k for k in range(len(self.actors))]
        self._reset_seeds()
        return self._join(self.ray.get([a.reset.remote(s) for a, s in zip(self.actors, seeds, strict=True)]))

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self) -> tuple[Any, np.ndarray, np.ndarray, list[dict]]:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async(); call step(actions)")
        n = self.per_actor
        results = self.ray.get(
            [a.step.remote(self._actions[k * n : (k + 1) * n]) for k, a in enumerate(self.actors)]
        )
        self._actions = None
        obs = self._join([r[0] for r in results])
        rewards = np.concatenate([r[1] for r in results]).astype(np.float64)
        dones = np.concatenate([r[2] for r in results])
        infos = [info for r in results for info in r[3]]
        valid = np.concatenate([r[4] for r in results])
        for r in results:
            self.episode_stats.extend(r[5])
        if self.normalizer is not None:
            rewards = self.normalizer(rewards, dones, valid)
        return obs, rewards.astype(np.float32), dones, infos

    def _call(self, what: str, name: str, indices: Any, *args: Any, **kwargs: Any) -> list[Any]:
        by_actor: dict[int, list[int]] = {}
        for i in self._get_indices(indices):
            by_actor.setdefault(i // self.per_actor, []).append(i % self.per_actor)
        calls = [self.actors[k].call.remote(what, name, local, args, kwargs) for k, local in by_actor.items()]
        return [x for part in self.ray.get(calls) for x in part]

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return self._call("get", attr_name, indices)

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        self._call("set", attr_name, indices, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        return self._call("method", method_name, indices, *method_args, **method_kwargs)

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def close(self) -> None:
        """Close the games, end the actors, and shut Ray down if this VecEnv started it."""
        if not self.ray.is_initialized():  # shut down by another VecEnv that started it
            self.actors = []
            return
        try:
            self.ray.get([a.close.remote() for a in self.actors])
        finally:
            for a in self.actors:
                self.ray.kill(a)
            self.actors = []
            if self._started:
                self.ray.shutdown()
