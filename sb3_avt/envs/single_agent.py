"""Single-agent gymnasium views of one role of the game, the other agents driven by actors.

``SingleAgentEnv(parallel_env(...), role="tracker", opponents={...})`` is a ``gymnasium.Env`` that SB3
can train directly. Roles left out of ``opponents`` must be scripted (driven by the navigator).
The tracker acts first (SPEC section 4): when the learner is not the tracker, the tracker's action
of the coming step is chosen before the learner's observation is returned, and written into the
``tracker_action`` field of every target and distractor observation.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from sb3_avt.envs.dynamics import check_action
from sb3_avt.envs.observations import with_tracker_action
from sb3_avt.envs.tracking_env import TARGET, TRACKER, EnvClosedError, TrackingParallelEnv

if TYPE_CHECKING:
    from sb3_avt.common.actors import Actor

ROLES = ("tracker", "target", "distractor")


def role_of(agent: str) -> str:
    """``"tracker"``, ``"target"`` or ``"distractor"`` for an agent name."""
    return "distractor" if agent.startswith("distractor_") else agent


class SingleAgentEnv(gym.Env):
    """One agent of the game as a gymnasium env.

    Args:
        env: the parallel game (owned: ``close`` closes it).
        agent: the learner, ``"tracker"``, ``"target"`` or ``"distractor_j"``.
        opponents: an :class:`~sb3_avt.common.actors.Actor` per role (``"tracker"``, ``"target"``,
            ``"distractor"``) for every other role that acts; one actor drives all distractors.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # one step is DT = 0.1 s

    def __init__(
        self, env: TrackingParallelEnv, agent: str = TRACKER, opponents: Mapping[str, Actor] | None = None
    ):
        if agent not in env.possible_agents:
            raise ValueError(f"unknown agent {agent!r}; valid: {env.possible_agents}")
        opponents = dict(opponents or {})
        bad = [r for r in opponents if r not in ROLES]
        if bad:
            raise ValueError(f"opponent roles {bad} unknown; valid: {list(ROLES)}")
        needed = {role_of(a) for a in env.possible_agents if a != agent}
        missing = sorted(needed - set(opponents))
        if missing:
            raise ValueError(
                f"no actor for roles {missing}: give them in opponents= or make them scripted in the env"
            )
        self.env = env
        self.agent = agent
        self.opponents = opponents
        self.observation_space = env.observation_space(agent)
        self.action_space = env.action_space(agent)
        self.render_mode = env.render_mode
        self._pending_tracker: int | None = None

    def _others(self) -> list[str]:
        return [a for a in self.env.agents if a != self.agent]

    def _actor_of(self, agent: str) -> Actor:
        return self.opponents[role_of(agent)]

    def _prepare(self, obs: dict[str, Any]) -> dict[str, Any]:
        """Let the tracker act first, when it is an opponent, and tell the others its action."""
        self._obs = obs
        self._pending_tracker = None
        if self.agent != TRACKER and TRACKER in obs:
            self._pending_tracker = self.opponents["tracker"].act({TRACKER: obs[TRACKER]})[TRACKER]
            for a in obs:
                if a != TRACKER:
                    obs[a] = with_tracker_action(obs[a], self._pending_tracker)
        return obs

    def _check_open(self, method: str) -> None:
        if self.env.closed:
            raise EnvClosedError.calling(method)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        self._check_open("reset")
        super().reset(seed=seed)
        obs, infos = self.env.reset(seed=seed, options=options)
        by_role: dict[str, list[str]] = {}
        for a in self._others():
            by_role.setdefault(role_of(a), []).append(a)
        for role, agents in by_role.items():
            self.opponents[role].reset(agents)
        obs = self._prepare(obs)
        return obs[self.agent], self._info(infos)

    def _info(self, infos: dict[str, dict]) -> dict:
        info = dict(infos.get(self.agent, {}))
        if self.agent != TRACKER and TRACKER in infos:
            info["tracker"] = infos[TRACKER]
        return info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        self._check_open("step")
        # Checked before any opponent acts: a refused action leaves the actors' memories as they were.
        actions: dict[str, int] = {self.agent: check_action(self.agent, action)}
        by_role: dict[str, dict[str, Any]] = {}
        for a in self._others():
            if a == TRACKER and self._pending_tracker is not None:
                actions[a] = self._pending_tracker
            else:
                obs_a = self._obs[a]
                if self.agent == TRACKER:  # the learner tracker acts first: the others see its action
                    obs_a = with_tracker_action(obs_a, actions[TRACKER])
                by_role.setdefault(role_of(a), {})[a] = obs_a
        for role, obs in by_role.items():
            actions.update(self.opponents[role].act(obs))
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        terminated, truncated = terms[self.agent], truncs[self.agent]
        if not (terminated or truncated):
            obs = self._prepare(obs)
        return obs[self.agent], rewards[self.agent], terminated, truncated, self._info(infos)

    def render(self) -> np.ndarray | None:
        return self.env.render()

    def close(self) -> None:
        self.env.close()


__all__ = ["ROLES", "TARGET", "TRACKER", "SingleAgentEnv", "role_of"]
