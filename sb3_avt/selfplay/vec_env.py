"""The single-learner view of the game for self-play: an SB3 ``VecEnv`` over several games.

One learner role (tracker, target or distractor) is trained; every other role is played by frozen
opponents that act inside ``step``. Per game and episode an :class:`OpponentSource` picks the
opponents (for example a team sampled from the zoo); agents of all games that share an opponent
are run in one batched ``predict`` call, each with its own recurrent state; actors of pool
snapshots that share a :class:`~sb3_avt.selfplay.snapshot_bank.SnapshotBank` (the pool's target
and distractor snapshots together) run in one grouped pass, whatever snapshot each game drew.

The tracker acts first (SPEC section 4): whenever the tracker is an opponent, its action for the
coming step is chosen as soon as its observation exists, and written into the ``tracker_action``
field of the target's and the distractors' observations, the learner's included.

Slots: for the tracker and target learners one slot per game. For the distractor learner one slot
per *possible* distractor of each game (``num_games x high``), so every present distractor's
experience is collected with the shared policy; slots of distractors absent this episode return an
all-zero observation (its ``mask`` is all zero, which no real observation has) and reward 0. The
buffer in :mod:`sb3_avt.selfplay.buffers` derives validity from that mask and keeps those steps out
of the loss. The distractor count changes only at a game's reset, which is an episode boundary of
all its slots, so no return or advantage ever runs across a dead and a live stretch.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import replace
from typing import Any, Protocol

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv

from sb3_avt.common.actors import Actor
from sb3_avt.envs.config import SCRIPTABLE_ROLES, EnvConfig
from sb3_avt.envs.observations import with_tracker_action
from sb3_avt.envs.single_agent import ROLES, role_of
from sb3_avt.envs.tracking_env import TRACKER, TrackingParallelEnv, distractor_name
from sb3_avt.measure.metrics import EpisodeAccumulator, EpisodeRecord
from sb3_avt.selfplay.normalize import ReturnNormalizer
from sb3_avt.selfplay.snapshot_bank import act_many


class OpponentSource(Protocol):
    """Chooses the frozen players of one game for one episode."""

    def draw(self, roles: Sequence[str], rng: np.random.Generator) -> Mapping[str, Actor]:
        """An actor for each of ``roles``; actors may be shared across games (they are batched)."""
        ...


class FixedOpponents:
    """The same actor per role in every game and episode (e.g. the other roles' current models)."""

    def __init__(self, actors: Mapping[str, Actor]) -> None:
        bad = [r for r in actors if r not in ROLES]
        if bad:
            raise ValueError(f"opponent roles {bad} unknown; valid: {list(ROLES)}")
        self.actors = dict(actors)

    def draw(self, roles: Sequence[str], rng: np.random.Generator) -> Mapping[str, Actor]:
        missing = [r for r in roles if r not in self.actors]
        if missing:
            raise ValueError(f"no opponent for roles {missing}; have {sorted(self.actors)}")
        return {r: self.actors[r] for r in roles}


def recent_stats(envs: Iterable[SelfPlayVecEnv]) -> dict[str, float]:
    """Means over the recent episodes of ``envs`` (``recent_tracker_return``, ``recent_success``,
    ``recent_distractors_in_view``, ``recent_length``); empty before any episode has ended."""
    stats = [s for env in envs for s in env.episode_stats]
    if not stats:
        return {}
    return {
        f"recent_{k}": float(np.mean([s[k] for s in stats]))
        for k in ("tracker_return", "success", "distractors_in_view", "length")
    }


def _zeros_like_space(space: spaces.Space) -> Any:
    if isinstance(space, spaces.Dict):
        return {k: np.zeros(s.shape, dtype=s.dtype) for k, s in space.spaces.items()}
    return np.zeros(space.shape, dtype=space.dtype)


class SelfPlayVecEnv(VecEnv):
    """``num_games`` games seen by one learner role, opponents acting inside ``step``.

    Args:
        config: the game; roles in ``config.scripted`` are driven by the navigator instead.
        learner: ``"tracker"``, ``"target"`` or ``"distractor"``.
        opponents: picks the other roles' actors per game and episode.
        num_games: games run side by side (in this process).
        seed: seeds the games' episode seeds and the opponent draws.
        normalizer: optional running reward normaliser of the learner's role; ``info["episode"]``
            always reports the raw return.
        stats_window: how many finished episodes ``episode_stats`` summarises.
        scripted_games: how many of the games (the last ones) have every non-learner role driven
            by the scripted navigator instead of by ``opponents`` (e.g. fine-tuning the tracker on a
            mix of pool teams and Nav-x walkers); 0 to ``num_games``.
    """

    @staticmethod
    def check_scripted(scripted_games: int, num_games: int, learner: str) -> None:
        """Raise ``ValueError`` unless ``scripted_games`` of ``num_games`` games can be scripted."""
        if not 0 <= scripted_games <= num_games:
            raise ValueError(f"scripted_games={scripted_games!r} invalid; valid: 0 to num_games={num_games}")
        if scripted_games and learner != "tracker":
            raise ValueError(
                f"scripted_games needs the tracker learner (the navigator drives the others), got {learner!r}"
            )

    def __init__(
        self,
        config: EnvConfig,
        learner: str,
        opponents: OpponentSource,
        num_games: int = 8,
        seed: int = 0,
        normalizer: ReturnNormalizer | None = None,
        stats_window: int = 100,
        scripted_games: int = 0,
    ) -> None:
        if learner not in ROLES:
            raise ValueError(f"unknown learner role {learner!r}; valid: {list(ROLES)}")
        if learner in config.scripted:
            raise ValueError(f"learner role {learner!r} is scripted in the config; remove it from scripted")
        if num_games < 1:
            raise ValueError(f"num_games={num_games!r} invalid; valid: a positive int")
        self.check_scripted(scripted_games, num_games, learner)
        low, high = config.distractor_range
        if learner == "distractor" and high == 0:
            raise ValueError("the distractor learner needs num_distractors with a high end of at least 1")
        self.config = config
        self.learner = learner
        self.scripted_games = scripted_games
        self.opponents = opponents
        self.normalizer = normalizer
        self.games: list[TrackingParallelEnv] = []
        walkers = replace(config, scripted=tuple(r for r in SCRIPTABLE_ROLES if r != learner))
        try:
            for g in range(num_games):
                self.games.append(TrackingParallelEnv(walkers if g >= num_games - scripted_games else config))
        except Exception:
            for g in self.games:
                g.close()
            raise
        self.slot_agents = [distractor_name(j) for j in range(high)] if learner == "distractor" else [learner]
        first = self.slot_agents[0]
        super().__init__(
            num_games * len(self.slot_agents),
            self.games[0].observation_space(first),
            self.games[0].action_space(first),
        )
        self._zero_obs = _zeros_like_space(self.observation_space)
        self.rng = np.random.default_rng(seed)
        self._obs: list[dict[str, Any]] = [{} for _ in self.games]
        self._actors: list[dict[str, Actor]] = [{} for _ in self.games]
        self._pending: list[int | None] = [None] * num_games
        self._returns = np.zeros(self.num_envs)
        self._lengths = np.zeros(self.num_envs, dtype=np.int64)
        self._trackers = [EpisodeAccumulator(config.max_steps) for _ in self.games]
        self.episode_stats: deque[dict[str, float]] = deque(maxlen=stats_window)
        #: Every finished episode's record, per game, in order (read by the batched evaluator).
        self.records: list[list[EpisodeRecord]] = [[] for _ in self.games]
        self.keep_records = False
        self._actions: np.ndarray | None = None

    @property
    def num_games(self) -> int:
        """Games stepped side by side (a vectorised step is one step of each)."""
        return len(self.games)

    # -- helpers -----------------------------------------------------------------------------------
    def _slot(self, g: int, j: int) -> int:
        return g * len(self.slot_agents) + j

    def _key(self, g: int, agent: str) -> str:
        return f"{g}:{agent}"

    def _start_game(self, g: int) -> None:
        game = self.games[g]
        obs, _ = game.reset(seed=int(self.rng.integers(2**31)))
        roles = sorted({role_of(a) for a in game.agents} - {self.learner})
        actors = dict(self.opponents.draw(roles, self.rng)) if roles else {}
        for role, actor in actors.items():
            keys = [self._key(g, a) for a in game.agents if role_of(a) == role]
            actor.reset(keys)
            observe = getattr(actor, "observe_game_reset", None)
            if callable(observe):  # e.g. passive trackers reading the target's true first box
                observe(keys, game)
        self._actors[g] = actors
        self._obs[g] = obs
        self._trackers[g] = EpisodeAccumulator(self.config.max_steps)

    def _opponent_agents(self, g: int) -> list[str]:
        return [a for a in self.games[g].agents if role_of(a) != self.learner]

    def _act_batched(self, requests: list[tuple[int, str]]) -> dict[tuple[int, str], int]:
        """Actions of (game, agent) pairs, one ``act`` call per distinct actor."""
        groups: dict[Hashable, tuple[Actor, dict[str, Any], dict[str, tuple[int, str]]]] = {}
        for g, a in requests:
            actor = self._actors[g][role_of(a)]
            _, obs, names = groups.setdefault(id(actor), (actor, {}, {}))
            key = self._key(g, a)
            obs[key] = self._obs[g][a]
            names[key] = (g, a)
        out: dict[tuple[int, str], int] = {}
        # Actors sharing a ``batch_group`` (a SnapshotBank of pool snapshots) run together.
        shared: dict[int, tuple[Any, list[tuple[Actor, dict[str, Any], dict[str, tuple[int, str]]]]]] = {}
        for actor, obs, names in groups.values():
            group = getattr(actor, "batch_group", None)
            if group is not None:
                shared.setdefault(id(group), (group, []))[1].append((actor, obs, names))
                continue
            for key, action in actor.act(obs).items():
                out[names[key]] = int(action)
        for _, items in shared.values():
            results = act_many([(actor, obs) for actor, obs, _ in items])
            for (_, _, names), actions in zip(items, results, strict=True):
                for key, action in actions.items():
                    out[names[key]] = int(action)
        return out

    def _tracker_first(self, games: Sequence[int]) -> None:
        """Choose the opponent tracker's next action in ``games`` and show it to the other players."""
        if self.learner == TRACKER:
            return
        requests = [(g, TRACKER) for g in games if TRACKER in self.games[g].agents]
        for (g, _), action in self._act_batched(requests).items():
            self._pending[g] = action
            obs = self._obs[g]
            for a in obs:
                if a != TRACKER:
                    obs[a] = with_tracker_action(obs[a], action)

    def _learner_obs(self, g: int, j: int) -> Any:
        agent = self.slot_agents[j]
        return self._obs[g].get(agent, self._zero_obs)

    def _stack(self, items: list[Any]) -> Any:
        if isinstance(self.observation_space, spaces.Dict):
            return {k: np.stack([o[k] for o in items]) for k in self.observation_space.spaces}
        return np.stack(items)

    def _valid(self) -> np.ndarray:
        return np.array(
            [
                self.slot_agents[j] in self.games[g].agents
                for g in range(len(self.games))
                for j in range(len(self.slot_agents))
            ]
        )

    def _all_obs(self) -> Any:
        return self._stack(
            [self._learner_obs(g, j) for g in range(len(self.games)) for j in range(len(self.slot_agents))]
        )

    # -- VecEnv API ----------------------------------------------------------------------------------
    def reset(self) -> Any:
        if self._seeds[0] is not None:
            self.rng = np.random.default_rng(self._seeds[0])
        self._reset_seeds()
        for g in range(len(self.games)):
            self._start_game(g)
        self._tracker_first(range(len(self.games)))
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return self._all_obs()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self) -> tuple[Any, np.ndarray, np.ndarray, list[dict]]:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async(); call step(actions)")
        valid = self._valid()
        requests = [
            (g, a)
            for g in range(len(self.games))
            for a in self._opponent_agents(g)
            if not (a == TRACKER and self._pending[g] is not None)
        ]
        opponent_actions = self._act_batched(requests)
        rewards = np.zeros(self.num_envs, dtype=np.float64)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        restarted = []
        for g, game in enumerate(self.games):
            actions = {
                a: opponent_actions[(g, a)] for a in self._opponent_agents(g) if (g, a) in opponent_actions
            }
            if self._pending[g] is not None:
                actions[TRACKER] = self._pending[g]
                self._pending[g] = None
            for j, agent in enumerate(self.slot_agents):
                if agent in game.agents:
                    actions[agent] = int(self._actions[self._slot(g, j)])
            obs, rew, term, trunc, info = game.step(actions)
            self._obs[g] = obs
            tracker_info = info[TRACKER]
            self._trackers[g].add(rew.get(TRACKER, 0.0), tracker_info)
            done = bool(term[TRACKER] or trunc[TRACKER])
            for j, agent in enumerate(self.slot_agents):
                s = self._slot(g, j)
                dones[s] = done
                if agent not in rew:
                    continue
                rewards[s] = rew[agent]
                self._returns[s] += rew[agent]
                self._lengths[s] += 1
                infos[s] = {"tracker": tracker_info, "collision": info[agent]["collision"]}
            if done:
                self._finish_game(g, obs, bool(term[TRACKER]), infos)
                restarted.append(g)
        if self.normalizer is not None:
            rewards = self.normalizer(rewards, dones, valid)
        self._tracker_first(range(len(self.games)))
        self._actions = None
        return self._all_obs(), rewards.astype(np.float32), dones, infos

    def _finish_game(self, g: int, final_obs: dict[str, Any], terminated: bool, infos: list[dict]) -> None:
        record = self._trackers[g].record()
        if self.keep_records:
            self.records[g].append(record)
        self.episode_stats.append(
            {
                "tracker_return": record.episode_return,
                "length": record.length,
                "success": float(record.success),
                "distractors_in_view": record.distractors_in_view,
                "num_distractors": record.num_distractors,
            }
        )
        for j, agent in enumerate(self.slot_agents):
            s = self._slot(g, j)
            info = infos[s]
            info["terminal_observation"] = final_obs.get(agent, self._zero_obs)
            info["TimeLimit.truncated"] = not terminated
            if self._lengths[s] > 0:
                info["episode"] = {"r": float(self._returns[s]), "l": int(self._lengths[s])}
            self._returns[s] = 0.0
            self._lengths[s] = 0
        for role, actor in self._actors[g].items():
            forget = getattr(actor, "forget", None)
            if callable(forget):
                forget([self._key(g, a) for a in self.games[g].possible_agents if role_of(a) == role])
        self._start_game(g)

    def close(self) -> None:
        for game in self.games:
            game.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [
            getattr(self.games[i // len(self.slot_agents)], attr_name) for i in self._get_indices(indices)
        ]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        for i in self._get_indices(indices):
            setattr(self.games[i // len(self.slot_agents)], attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        return [
            getattr(self.games[i // len(self.slot_agents)], method_name)(*method_args, **method_kwargs)
            for i in self._get_indices(indices)
        ]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [game.tracker_view() if game.agents else None for game in self.games]
