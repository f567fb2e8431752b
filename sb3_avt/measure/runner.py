"""Run a tracker for N episodes in a setting of the paper and collect its metrics.

Settings (SPEC section 3): ``"nav-x"``, the target and ``x`` distractors driven by the scripted
navigator, and ``"meta-x"``, the target and ``x`` distractors driven by given actors (the learned
meta policies). Episode ``i`` resets the env with seed ``seed + i``, so a run is reproducible and
two trackers evaluated with the same seed meet the same initial layouts.

The tracker may be an :class:`~sb3_avt.common.actors.Actor`, a plain function ``obs -> action`` or an
SB3 model or policy (sampled actions by default, as the reference evaluation does). The runner lets
the tracker act first and shows its action to the target and distractors of the same step, as in
self-play (SPEC section 4).

Example:
    >>> from sb3_avt.evaluation import PrivilegedFollower, evaluate
    >>> result = evaluate(PrivilegedFollower(), "nav-2", n_episodes=10, progress=False)
    >>> result.summary["SR"]  # doctest: +SKIP
    1.0
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

from tqdm.auto import tqdm

from sb3_avt.common.actors import Actor, CallableActor, SB3Actor
from sb3_avt.envs import TRACKER, parallel_env, role_of, with_tracker_action
from sb3_avt.envs.constants import MAX_DISTRACTORS
from sb3_avt.measure.metrics import EpisodeAccumulator, EpisodeRecord, summarise

SETTING_KINDS = ("nav", "meta")
#: Env arguments a caller may set; the distractor count and the scripted roles come from the setting.
ENV_KWARGS = (
    "scene",
    "observation",
    "image_size",
    "augment",
    "augment_looks",
    "range_readings",
    "tracker_motion",
    "random_obstacles",
    "occupancy_grid",
    "target_memory",
    "max_steps",
    "renderer",
    "visibility",
    "collision",
)
OPPONENT_ROLES = ("target", "distractor")
_SETTING_RE = re.compile(r"^\s*(nav|meta)[-_ ]?(\d+)\s*$", re.IGNORECASE)


@dataclass(frozen=True)
class Setting:
    """An evaluation setting: who drives the target and distractors, and how many distractors.

    Attributes:
        kind: ``"nav"`` (scripted navigator) or ``"meta"`` (given opponent actors).
        num_distractors: ``0..4``.
    """

    kind: str
    num_distractors: int

    def __post_init__(self) -> None:
        if self.kind not in SETTING_KINDS:
            raise ValueError(f"unknown setting kind {self.kind!r}; valid: {list(SETTING_KINDS)}")
        if not 0 <= self.num_distractors <= MAX_DISTRACTORS:
            raise ValueError(
                f"num_distractors={self.num_distractors} out of range; valid: 0..{MAX_DISTRACTORS}"
            )

    @classmethod
    def parse(cls, value: str | Setting) -> Setting:
        """``"nav-2"``, ``"Meta-4"``, ... (case-insensitive) or a ``Setting``, to a ``Setting``."""
        if isinstance(value, Setting):
            return value
        match = _SETTING_RE.match(value) if isinstance(value, str) else None
        if match is None or int(match.group(2)) > MAX_DISTRACTORS:
            raise ValueError(
                f"unknown setting {value!r}; valid: 'nav-x' or 'meta-x' with x in 0..{MAX_DISTRACTORS}, e.g. 'nav-0'"
            )
        return cls(match.group(1).lower(), int(match.group(2)))

    @property
    def name(self) -> str:
        """The canonical string, e.g. ``"nav-2"``."""
        return f"{self.kind}-{self.num_distractors}"

    @property
    def scripted(self) -> tuple[str, ...]:
        """Roles the env drives with its navigator."""
        return ("target", "distractor") if self.kind == "nav" else ()

    def __str__(self) -> str:
        return self.name


@dataclass
class EvaluationResult:
    """Records and metrics of one tracker in one setting.

    Attributes:
        setting: the setting's name, e.g. ``"nav-2"``.
        records: one :class:`EpisodeRecord` per episode, in seed order.
        summary: :func:`~sb3_avt.measure.metrics.summarise` of the records.
        config: how the run was made (episodes, seed, env arguments, sampling).
    """

    setting: str
    records: list[EpisodeRecord]
    summary: dict[str, Any]
    config: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (see :meth:`from_dict`)."""
        return {
            "setting": self.setting,
            "summary": self.summary,
            "config": self.config,
            "records": [asdict(r) for r in self.records],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> EvaluationResult:
        """The inverse of :meth:`to_dict`."""
        return cls(
            setting=data["setting"],
            records=[EpisodeRecord(**r) for r in data["records"]],
            summary=dict(data["summary"]),
            config=dict(data.get("config", {})),
        )


def as_actor(tracker: Any, deterministic: bool = False) -> Actor:
    """An :class:`~sb3_avt.common.actors.Actor` from an actor, an SB3 model or policy, or a callable.

    Args:
        tracker: the object to wrap.
        deterministic: for SB3 models, take the most likely action instead of sampling.

    Raises:
        TypeError: for anything else.
    """
    if isinstance(tracker, Actor):
        return tracker
    if hasattr(tracker, "predict"):
        return SB3Actor(tracker, deterministic=deterministic)
    if callable(tracker):
        return CallableActor(tracker)
    raise TypeError(
        f"cannot drive an agent with a {type(tracker).__name__}; valid: an Actor (reset/act), "
        "an SB3 model or policy (predict), or a callable obs -> action"
    )


def _check_env_kwargs(env_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    env_kwargs = dict(env_kwargs or {})
    bad = sorted(set(env_kwargs) - set(ENV_KWARGS))
    if bad:
        raise ValueError(
            f"env_kwargs {bad} not allowed (the setting fixes the distractors and scripted roles); "
            f"valid keys: {list(ENV_KWARGS)}"
        )
    return env_kwargs


def _opponent_actors(
    setting: Setting, opponents: Mapping[str, Any] | None, deterministic: bool
) -> dict[str, Actor]:
    if setting.kind == "nav":
        if opponents:
            raise ValueError(
                f"setting {setting.name!r} drives the target and distractors with the scripted navigator; "
                "pass opponents only for 'meta-x' settings"
            )
        return {}
    opponents = dict(opponents or {})
    bad = sorted(set(opponents) - set(OPPONENT_ROLES))
    if bad:
        raise ValueError(f"opponent roles {bad} unknown; valid: {list(OPPONENT_ROLES)}")
    needed = ["target"] + (["distractor"] if setting.num_distractors else [])
    missing = [r for r in needed if r not in opponents]
    if missing:
        raise ValueError(
            f"setting {setting.name!r} needs opponents for roles {missing}: give "
            "opponents={'target': ..., 'distractor': ...} (actors, SB3 models or callables)"
        )
    return {role: as_actor(opponents[role], deterministic) for role in needed}


def _seed_torch(seed: int) -> None:
    import torch  # only when an SB3 actor samples, so plain evaluations do not import torch

    torch.manual_seed(seed)


def evaluate(
    tracker: Any,
    setting: str | Setting,
    n_episodes: int = 100,
    seed: int = 0,
    opponents: Mapping[str, Any] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    deterministic: bool = False,
    progress: bool = True,
) -> EvaluationResult:
    """Evaluate a tracker for ``n_episodes`` episodes of one setting.

    Args:
        tracker: an Actor, an SB3 model or policy, or a callable ``obs -> action``; reset at every
            episode start. An actor with an ``observe_reset(env)`` method is also handed the env
            right after each reset (privileged first-frame facts, e.g. ``env.target_box()``).
        setting: ``"nav-x"`` or ``"meta-x"`` (``x`` distractors, 0..4), or a :class:`Setting`.
        n_episodes: episodes to run (the paper uses 100).
        seed: episode ``i`` uses env seed ``seed + i`` (and torch seed ``seed + i`` when an SB3 model
            samples actions).
        opponents: for ``meta-x``, the drivers of roles ``"target"`` and ``"distractor"`` (one actor
            drives all distractors); not allowed for ``nav-x``.
        env_kwargs: passed to :func:`sb3_avt.envs.parallel_env`: ``scene``, ``observation``,
            ``image_size``, ``augment``, ``max_steps``, ``renderer``, ``visibility``.
        deterministic: SB3 models take the most likely action instead of sampling.
        progress: show a tqdm progress bar.

    Returns:
        The records and summary of the run.

    Raises:
        ValueError: unknown setting, bad ``env_kwargs``, missing or unexpected opponents.
    """
    setting = Setting.parse(setting)
    if not isinstance(n_episodes, int) or isinstance(n_episodes, bool) or n_episodes < 1:
        raise ValueError(f"n_episodes={n_episodes!r} invalid; valid: a positive int")
    env_kwargs = _check_env_kwargs(env_kwargs)
    actor, drivers, samples_torch = _players(tracker, setting, opponents, deterministic)
    env = parallel_env(num_distractors=setting.num_distractors, scripted=setting.scripted, **env_kwargs)
    records: list[EpisodeRecord] = []
    bar = tqdm(total=n_episodes, desc=setting.name, disable=not progress, leave=False)
    try:
        for i in range(n_episodes):
            episode_seed = seed + i
            if samples_torch:
                _seed_torch(episode_seed)
            records.append(_run_episode(env, actor, drivers, episode_seed))
            bar.update()
            bar.set_postfix(SR=f"{sum(r.success for r in records) / len(records):.2f}")
    finally:
        bar.close()
        env.close()
    config = {
        "n_episodes": n_episodes,
        "seed": seed,
        "num_distractors": setting.num_distractors,
        "env_kwargs": env_kwargs,
        "deterministic": deterministic,
    }
    return EvaluationResult(setting.name, records, summarise(records), config)


def replay_episode(
    tracker: Any,
    setting: str | Setting,
    seed: int,
    on_step: Callable[[Any], None],
    opponents: Mapping[str, Any] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    deterministic: bool = False,
) -> EpisodeRecord:
    """Run the episode that :func:`evaluate` ran with env seed ``seed``, calling ``on_step(env)``.

    Same players, seeds and order of random draws as :func:`evaluate`, so episode ``i`` of
    ``evaluate(..., seed=s)`` is replayed by ``replay_episode(..., seed=s + i)`` (for example to
    record a failure's frames: ``on_step`` is called after the reset and after every step, and may
    render, which draws no random numbers).

    Returns:
        The episode's record, to compare with the evaluated one.
    """
    setting = Setting.parse(setting)
    env_kwargs = _check_env_kwargs(env_kwargs)
    actor, drivers, samples_torch = _players(tracker, setting, opponents, deterministic)
    env = parallel_env(num_distractors=setting.num_distractors, scripted=setting.scripted, **env_kwargs)
    try:
        if samples_torch:
            _seed_torch(seed)
        return _run_episode(env, actor, drivers, seed, on_step)
    finally:
        env.close()


def _players(
    tracker: Any, setting: Setting, opponents: Mapping[str, Any] | None, deterministic: bool
) -> tuple[Actor, dict[str, Actor], bool]:
    """The tracker's actor, the opponents' actors, and whether any of them samples with torch."""
    actor = as_actor(tracker, deterministic)
    drivers = _opponent_actors(setting, opponents, deterministic)
    samples_torch = any(isinstance(a, SB3Actor) and not a.deterministic for a in (actor, *drivers.values()))
    return actor, drivers, samples_torch


def _run_episode(
    env: Any,
    tracker: Actor,
    drivers: Mapping[str, Actor],
    seed: int,
    on_step: Callable[[Any], None] | None = None,
) -> EpisodeRecord:
    """One episode: the tracker acts first, the opponents see its action of the same step."""
    obs, _ = env.reset(seed=seed)
    by_role: dict[str, list[str]] = {}
    for agent in env.agents:
        if agent != TRACKER:
            by_role.setdefault(role_of(agent), []).append(agent)
    tracker.reset([TRACKER])
    observe_reset = getattr(tracker, "observe_reset", None)
    if callable(observe_reset):  # e.g. a passive tracker reading the target's true first box
        observe_reset(env)
    for role, agents in by_role.items():
        drivers[role].reset(agents)
    acc = EpisodeAccumulator(env.config.max_steps, seed)
    if on_step is not None:
        on_step(env)
    while env.agents:
        action = tracker.act({TRACKER: obs[TRACKER]})[TRACKER]
        actions = {TRACKER: action}
        for role, agents in by_role.items():
            actions.update(drivers[role].act({a: with_tracker_action(obs[a], action) for a in agents}))
        obs, rewards, _, _, infos = env.step(actions)
        acc.add(rewards[TRACKER], infos[TRACKER])
        if on_step is not None:
            on_step(env)
    return acc.record()


def evaluate_settings(
    tracker: Any,
    settings: Iterable[str | Setting],
    on_result: Callable[[EvaluationResult], None] | None = None,
    **kwargs: Any,
) -> dict[str, EvaluationResult]:
    """:func:`evaluate` in several settings with the same seeds.

    Args:
        tracker: as for :func:`evaluate`.
        settings: e.g. ``["nav-0", "nav-1", "nav-2", "nav-3", "nav-4"]``.
        on_result: called with each result as soon as it is ready (e.g. to save partial results).
        **kwargs: the other arguments of :func:`evaluate`.

    Returns:
        Results keyed by setting name, in the given order.
    """
    parsed = [Setting.parse(s) for s in settings]  # fail on a bad name before running anything
    if not parsed:
        raise ValueError("settings is empty; give at least one, e.g. ['nav-0']")
    results: dict[str, EvaluationResult] = {}
    for s in parsed:
        results[s.name] = evaluate(tracker, s, **kwargs)
        if on_result is not None:
            on_result(results[s.name])
    return results


__all__ = [
    "ENV_KWARGS",
    "SETTING_KINDS",
    "EvaluationResult",
    "Setting",
    "as_actor",
    "evaluate",
    "evaluate_settings",
]
