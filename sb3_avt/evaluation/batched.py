"""Batched evaluation of a tracker over many games at once (Nav-x and Meta-x settings).

Runs ``num_games`` games side by side through :class:`~sb3_avt.selfplay.vec_env.SelfPlayVecEnv`,
with the tracker (any :class:`~sb3_avt.common.actors.Actor`) acting in all of them in one batched
call and the opponents drawn per episode from an opponent source (a pool for Meta-x, nothing for
Nav-x, where the navigator drives them). Each game plays a fixed quota of episodes and only those
count, so short episodes are not over-represented; episode seeds come from ``seed``.
"""

from __future__ import annotations

import math

import numpy as np
import torch as th
from tqdm.auto import tqdm

from sb3_avt.common.actors import Actor
from sb3_avt.envs.config import EnvConfig
from sb3_avt.measure.metrics import EpisodeRecord
from sb3_avt.selfplay.vec_env import FixedOpponents, OpponentSource, SelfPlayVecEnv


def evaluate_batched(
    tracker: Actor,
    config: EnvConfig,
    n_episodes: int = 100,
    opponents: OpponentSource | None = None,
    seed: int = 0,
    num_games: int = 10,
    progress: bool = True,
    desc: str = "evaluate",
) -> list[EpisodeRecord]:
    """Records of ``n_episodes`` episodes of ``tracker`` in the game ``config``.

    Args:
        tracker: drives the tracker of every game (its ``reset`` is called per episode and game,
            then its ``observe_game_reset(agents, game)`` if it has one, e.g.
            :class:`~sb3_avt.baselines.two_stage.TwoStageTrackers`).
        config: the game; scripted roles are driven by the navigator.
        n_episodes: episodes to record in all.
        opponents: actors of the roles that are not scripted (``ValueError`` if some are needed
            and none is given).
        seed: seeds the games' episodes, the opponent draws and torch's generator (the actions
            SB3 players sample), so the records do not depend on what ran before in the process;
            the caller's torch generator is restored afterwards (an evaluation inside a training
            run leaves the run's random stream alone).
            Episodes are not paired one by one across two calls that differ (say, in the
            visibility rule): the games share one torch stream, so once an episode ends at another
            step, the later samples differ.
        num_games: games run side by side.
        progress: show a progress bar.
        desc: the progress bar's label.
    """
    if n_episodes < 1:
        raise ValueError(f"n_episodes={n_episodes!r} invalid; valid: a positive int")
    needs = [r for r in ("target", "distractor") if r not in config.scripted]
    if needs and opponents is None:
        raise ValueError(
            f"roles {needs} are not scripted: give opponents= (e.g. PoolOpponents) or script them"
        )
    num_games = min(num_games, n_episodes)
    quota = math.ceil(n_episodes / num_games)
    env = SelfPlayVecEnv(config, "tracker", opponents or FixedOpponents({}), num_games=num_games, seed=seed)
    env.keep_records = True
    try:
        with th.random.fork_rng(devices=[]):
            th.manual_seed(seed)
            _play(tracker, env, quota, progress, desc)
    finally:
        env.close()
    records = [rec for game in env.records for rec in game[:quota]]
    return records[:n_episodes] if len(records) > n_episodes else records


def _play(tracker: Actor, env: SelfPlayVecEnv, quota: int, progress: bool, desc: str) -> None:
    """Step all of ``env``'s games until each has recorded ``quota`` episodes."""
    keys = [f"game{g}" for g in range(len(env.games))]
    observe = getattr(tracker, "observe_game_reset", None)  # e.g. passive trackers' first box

    def start(games: list[int]) -> None:
        tracker.reset([keys[g] for g in games])
        if callable(observe):
            for g in games:
                observe([keys[g]], env.games[g])

    obs = env.reset()
    start(list(range(len(keys))))
    bar = tqdm(total=len(keys) * quota, desc=desc, disable=not progress, leave=False, dynamic_ncols=True)
    done_before = 0
    while min(len(r) for r in env.records) < quota:
        batch = {k: _slot(obs, g) for g, k in enumerate(keys)}
        actions = tracker.act(batch)
        obs, _, dones, _ = env.step(np.array([actions[k] for k in keys]))
        finished = [g for g, d in enumerate(dones) if d]
        if finished:
            start(finished)
            total = sum(min(len(r), quota) for r in env.records)
            bar.update(total - done_before)
            done_before = total
    bar.close()


def _slot(obs, g: int):
    if isinstance(obs, dict):
        return {k: v[g] for k, v in obs.items()}
    return obs[g]
