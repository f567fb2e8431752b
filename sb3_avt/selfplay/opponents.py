"""Opponent sources of self-play: frozen teams drawn from the pool, or fixed in-memory models."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from gymnasium import spaces

from sb3_avt.common.actors import Actor, SB3Actor
from sb3_avt.envs.observations import state_space
from sb3_avt.pool.zoo import Entry, Zoo, ZooError
from sb3_avt.selfplay.snapshot_bank import BankActor, SnapshotBank, bankable
from sb3_avt.selfplay.vec_env import FixedOpponents


class PoolOpponents:
    """Opponents drawn from the zoo at each episode start, as a team.

    The first pooled role (target before distractor) is drawn by ``strategy``; the other pooled
    roles take their snapshot of the same step when the pool has one (target and distractors that
    were trained together), else their own draw. Each snapshot gets one cached actor, shared by all
    games, so agents that face the same snapshot are batched.

    Args:
        zoo: the pool.
        strategy: ``"latest"``, ``"uniform"`` or ``"mostly_latest"``.
        fixed: actors for roles not taken from the pool (e.g. the learner's own current policy).
        deterministic: take the most likely action instead of sampling (the SPEC samples).
        observation_space: checked against every loaded snapshot.
        batched: hold meta-policy snapshots in :class:`SnapshotBank` s, one per network layout
            (target and distractor snapshots share one: both read the tracker's action), so that
            all games run one forward pass for all pooled opponents of a step whatever snapshots
            they drew (same actions as ``SB3Actor`` up to float rounding and the order of the
            random draws; other policies fall back to ``SB3Actor``).
    """

    def __init__(
        self,
        zoo: Zoo,
        strategy: str = "mostly_latest",
        fixed: Mapping[str, Actor] | None = None,
        deterministic: bool = False,
        observation_space: spaces.Space | None = None,
        batched: bool = True,
    ) -> None:
        self.zoo = zoo
        self.batched = batched
        self._banks: dict[bool, SnapshotBank] = {}
        self.strategy = strategy
        self.fixed = dict(fixed or {})
        self.deterministic = deterministic
        self.observation_space = observation_space if observation_space is not None else state_space()
        self._actors: dict[tuple[str, int, str], Actor] = {}
        self.drawn: list[dict[str, int]] = []

    def _actor(self, entry: Entry) -> Actor:
        key = (entry.role, entry.step, entry.sha256)
        if key not in self._actors:
            if len(self._actors) >= 64:
                self._actors.pop(next(iter(self._actors)))
            policy = self.zoo.load_policy(entry, expect_observation_space=self.observation_space)
            if self.batched and bankable(policy):
                # Keyed by layout, not role: target and distractor snapshots then run in one pass
                # (in a tracker phase that halves the opponents' forward calls a step).
                layout = bool(policy.features_extractor.use_tracker_action)
                bank = self._banks.get(layout)
                if bank is None or len(bank) >= 256:  # a full bank is left to the actors holding it
                    bank = self._banks[layout] = SnapshotBank(layout)
                self._actors[key] = BankActor(bank, bank.add(policy), deterministic=self.deterministic)
            else:
                self._actors[key] = SB3Actor(policy, deterministic=self.deterministic)
        return self._actors[key]

    def draw(self, roles: Sequence[str], rng: np.random.Generator) -> dict[str, Actor]:
        out: dict[str, Actor] = {r: self.fixed[r] for r in roles if r in self.fixed}
        pooled = [r for r in ("tracker", "target", "distractor") if r in roles and r not in self.fixed]
        team_step: int | None = None
        steps: dict[str, int] = {}
        for role in pooled:
            entry = None
            if team_step is not None:
                try:
                    entry = self.zoo.get(role, team_step)
                except ZooError:
                    entry = None
            if entry is None:
                entry = self.zoo.sample(role, rng, strategy=self.strategy)
            team_step = entry.step if team_step is None else team_step
            steps[role] = entry.step
            out[role] = self._actor(entry)
        if len(self.drawn) < 10_000:
            self.drawn.append(steps)
        return out


def snapshot_team(
    zoo: Zoo, step: int, roles: Sequence[str] = ("target", "distractor"), deterministic: bool = False
) -> FixedOpponents:
    """The pool's snapshots of ``roles`` at ``step``, as fixed opponents (one curriculum stage)."""
    actors = {}
    for role in roles:
        policy = zoo.load_policy(zoo.get(role, step), expect_observation_space=state_space())
        actors[role] = SB3Actor(policy, deterministic=deterministic)
    return FixedOpponents(actors)
