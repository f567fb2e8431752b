"""Actors: anything that picks actions for one or more agents of the game, episode by episode.

An actor sees a dict ``agent -> observation`` and returns ``agent -> action``. It is told when an
episode starts (``reset``), so recurrent actors can clear their state. Three kinds cover the project:

- :class:`CallableActor` wraps a plain function ``f(obs) -> action`` (hand-written controllers).
- :class:`SB3Actor` wraps a Stable-Baselines3 model or policy, recurrent or not, and runs all the
  agents it drives in one batched ``predict`` call, keeping one recurrent state per agent.
- :class:`RandomActor` samples uniformly, for baselines and smoke tests.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np
import torch as th


@runtime_checkable
class Actor(Protocol):
    """Picks actions for a set of agents; ``reset`` is called at each episode start."""

    def reset(self, agents: Sequence[str]) -> None: ...

    def act(self, observations: Mapping[str, Any]) -> dict[str, int]: ...


class CallableActor:
    """An actor from ``policy(obs) -> action``; if the object has ``reset()`` it is called per episode."""

    def __init__(self, policy: Callable[[Any], Any]) -> None:
        if not callable(policy):
            raise TypeError(f"policy must be callable, got {type(policy).__name__}")
        self.policy = policy

    def reset(self, agents: Sequence[str]) -> None:
        reset = getattr(self.policy, "reset", None)
        if callable(reset):
            reset()

    def act(self, observations: Mapping[str, Any]) -> dict[str, int]:
        return {a: int(self.policy(o)) for a, o in observations.items()}


class RandomActor:
    """Uniform random actions in ``Discrete(num_actions)`` from a given generator (the game's
    ``sb3_avt.envs.NUM_ACTIONS``; passed in, since this layer knows no game)."""

    def __init__(self, rng: np.random.Generator, num_actions: int) -> None:
        if isinstance(num_actions, bool) or not isinstance(num_actions, int) or num_actions < 1:
            raise ValueError(f"num_actions={num_actions!r} invalid; valid: a positive int")
        self.rng = rng
        self.num_actions = num_actions

    def reset(self, agents: Sequence[str]) -> None:
        pass

    def act(self, observations: Mapping[str, Any]) -> dict[str, int]:
        return {a: int(self.rng.integers(self.num_actions)) for a in observations}


def _stack(observations: Sequence[Any]) -> Any:
    first = observations[0]
    if isinstance(first, Mapping):
        return {k: np.stack([o[k] for o in observations]) for k in first}
    return np.stack(observations)


class SB3Actor:
    """Drives agents with an SB3 model (``PPO``, ``RecurrentPPO``, ...) or a bare policy.

    Recurrent state is kept per agent and cleared at ``reset``; all agents are batched into one
    ``predict`` call. ``deterministic=False`` samples actions, as the SPEC's evaluation does.
    """

    def __init__(self, model: Any, deterministic: bool = False) -> None:
        if not hasattr(model, "predict"):
            raise TypeError(f"model must have predict() (an SB3 model or policy), got {type(model).__name__}")
        self.model = model
        self.deterministic = deterministic
        policy = getattr(model, "policy", model)
        self._policy = policy
        self.recurrent = hasattr(policy, "lstm_actor") and hasattr(policy, "get_distribution")
        self._state: dict[str, Any] = {}
        self._start: dict[str, bool] = {}

    @property
    def observation_space(self) -> Any:
        """The observation space of the policy (what the env must give it)."""
        return self._policy.observation_space

    def reset(self, agents: Sequence[str]) -> None:
        """Start a new episode for ``agents``; other agents' states are kept (several games may share
        one actor, each agent name standing for one player of one game)."""
        for a in agents:
            self._state[a] = None
            self._start[a] = True

    def forget(self, agents: Sequence[str]) -> None:
        """Drop the state of agents that left (their names may come back later via ``reset``)."""
        for a in agents:
            self._state.pop(a, None)
            self._start.pop(a, None)

    def act(self, observations: Mapping[str, Any]) -> dict[str, int]:
        agents = list(observations)
        if not agents:
            return {}
        obs = _stack([observations[a] for a in agents])
        if not self.recurrent:
            actions, _ = self.model.predict(obs, deterministic=self.deterministic)
            return {a: int(x) for a, x in zip(agents, np.asarray(actions).reshape(-1), strict=True)}
        for a in agents:
            self._state.setdefault(a, None)
            self._start.setdefault(a, True)
        states = [self._state[a] for a in agents]
        if any(s is None for s in states):
            state = None if all(s is None for s in states) else self._fill(states)
        else:
            state = tuple(np.concatenate([s[i] for s in states], axis=1) for i in range(len(states[0])))
        starts = np.array([self._start[a] for a in agents], dtype=bool)
        actions, new_state = self._recurrent_predict(obs, state, starts)
        for k, a in enumerate(agents):
            self._state[a] = tuple(s[:, k : k + 1] for s in new_state)
            self._start[a] = False
        return {a: int(x) for a, x in zip(agents, np.asarray(actions).reshape(-1), strict=True)}

    def _recurrent_predict(
        self, obs: Any, state: Any, starts: np.ndarray
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """sb3-contrib's ``RecurrentActorCriticPolicy.predict`` for a batch that is always vectorised.

        Why not ``predict``: frozen opponents call this every step, and the stock wrapper's
        vectorisation checks and copies cost about a third of the call. Same computation
        (``obs_to_tensor``, then ``get_distribution`` from the given state with the episode starts
        zeroing it), same random draws; ``tests/test_actors.py`` pins it against ``predict``.
        """
        policy = self._policy
        policy.set_training_mode(False)
        obs_t, _ = policy.obs_to_tensor(obs)
        if state is None:
            shape = (policy.lstm_actor.num_layers, len(starts), policy.lstm_actor.hidden_size)
            state = (np.zeros(shape, dtype=np.float32), np.zeros(shape, dtype=np.float32))
        device = policy.device
        with th.no_grad():
            lstm_state = (
                th.as_tensor(state[0], dtype=th.float32, device=device),
                th.as_tensor(state[1], dtype=th.float32, device=device),
            )
            dist, (h, c) = policy.get_distribution(
                obs_t, lstm_state, th.as_tensor(starts, dtype=th.float32, device=device)
            )
            actions = dist.get_actions(deterministic=self.deterministic)
        return actions.cpu().numpy(), (h.cpu().numpy(), c.cpu().numpy())

    @staticmethod
    def _fill(states: list[Any]) -> tuple[np.ndarray, ...]:
        template = next(s for s in states if s is not None)
        filled = [s if s is not None else tuple(np.zeros_like(t) for t in template) for s in states]
        return tuple(np.concatenate([s[i] for s in filled], axis=1) for i in range(len(template)))
