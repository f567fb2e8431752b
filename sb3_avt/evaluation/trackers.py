"""Which tracker of a pool to evaluate, the observation it reads, and the method it stands for.

A pool holds several kinds of tracker entries: the meta stage's self-play snapshots and its
fine-tuned meta tracker (``metrics["meta_tracker"]``), distilled students (``metrics["student"]``,
with ``metrics["ablations"]`` naming the paper's ablation a run made, empty for the full method),
and the visual RL baselines' trackers (``metrics["method"]``: ``sarl``, ``sarl+``, ``advat``,
``advat+``, ``no_teacher``). These helpers pick one by kind and say which row of the paper's
tables its results fill (a key of :data:`sb3_avt.evaluation.paper.METHODS`).

:func:`resolve_tracker` is the one way every stage that runs a tracker (``evaluate``,
``adversarial_test``, ``demo``) turns a tracker's name into a :class:`ResolvedTracker`: a pool's
``meta`` / ``student`` / ``latest`` tracker, the privileged ``follower`` or ``planner``, ``random``, a
two-stage baseline (``csrt``, ``kcf``, ``mil`` with the box controller; ``nanotrack`` and the
privileged ``oracle`` box with the follow controller), or the path of an SB3 ``.zip`` (read from plain data and
tensors only, never unpickled).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from sb3_avt.baselines.box_controller import load_gains
from sb3_avt.baselines.follow_controller import DEFAULT_FOLLOW_GAINS, load_follow_controller
from sb3_avt.baselines.follower import PrivilegedFollower
from sb3_avt.baselines.planner import PrivilegedPlanner
from sb3_avt.baselines.two_stage import ORACLE, PASSIVE_TRACKERS, TwoStageTrackers
from sb3_avt.common.actors import Actor, RandomActor, SB3Actor
from sb3_avt.envs.constants import NUM_ACTIONS
from sb3_avt.envs.observations import TrackerView
from sb3_avt.evaluation.meta import meta_tracker_entry
from sb3_avt.evaluation.paper import method_of
from sb3_avt.pool.untrusted import load_untrusted_policy, sb3_algorithm
from sb3_avt.pool.zoo import Entry, Zoo, ZooError

#: ``meta``: the fine-tuned meta tracker (else the latest self-play tracker); ``student``: the latest
#: distilled student of the chosen ablation; ``latest``: the pool's latest tracker of any kind.
TRACKER_KINDS = ("meta", "student", "latest")
#: The distillation ablations a student can carry (``DistillConfig.ablations``).
STUDENT_ABLATIONS = ("no_curriculum", "no_attention")


def student_entry(zoo: Zoo, ablations: Sequence[str] = ()) -> Entry:
    """The pool's latest distilled student whose ablations are exactly ``ablations`` (empty: the full method).

    Raises:
        ValueError: an unknown ablation.
        ZooError: the pool has no such student.
    """
    bad = [a for a in ablations if a not in STUDENT_ABLATIONS]
    if bad:
        raise ValueError(f"unknown ablation {bad[0]!r}; valid: {list(STUDENT_ABLATIONS)}")
    wanted = sorted(ablations)
    students = [e for e in zoo.entries("tracker") if e.metrics.get("student")]
    matching = [e for e in students if sorted(e.metrics.get("ablations") or []) == wanted]
    if not matching:
        what = "full-method" if not wanted else "+".join(wanted)
        found = sorted(
            {"+".join(sorted(e.metrics.get("ablations") or [])) or "full method" for e in students}
        )
        raise ZooError(
            f"pool {zoo.root} has no {what} student (students there: {found or 'none'}); "
            "run python -m sb3_avt.distill with this pool first"
        )
    return matching[-1]


def tracker_entry(zoo: Zoo, kind: str = "meta", ablations: Sequence[str] = ()) -> Entry:
    """The tracker entry of ``kind`` (one of :data:`TRACKER_KINDS`); ``ablations`` selects a student.

    Raises:
        ValueError: an unknown kind, or ablations with a kind other than ``student``.
        ZooError: the pool has no such tracker.
    """
    if kind not in TRACKER_KINDS:
        raise ValueError(f"unknown tracker kind {kind!r}; valid: {list(TRACKER_KINDS)}")
    if ablations and kind != "student":
        raise ValueError(f"ablations {list(ablations)} select a student: use kind 'student', not {kind!r}")
    if kind == "meta":
        return meta_tracker_entry(zoo)
    if kind == "student":
        return student_entry(zoo, ablations)
    return zoo.latest("tracker")


def entry_method(entry: Entry) -> str:
    """The method key of the paper's tables that ``entry`` stands for.

    A student is ``ours`` (or its ablation: ``no_curriculum``, ``no_attention``, joined with ``+``
    when a run made several), a visual RL tracker its ``metrics["method"]`` (``no_teacher`` is the
    "w/o teacher-student learning" ablation), any other tracker of a pool the ``teacher``.
    """
    metrics = entry.metrics or {}
    if metrics.get("student"):
        ablations = sorted(metrics.get("ablations") or [])
        return "+".join(ablations) if ablations else "ours"
    if metrics.get("method"):
        return method_of({"method": str(metrics["method"])})
    return "teacher"


def describe(zoo: Zoo, entry: Entry) -> dict[str, Any]:
    """What a results file records of the tracker: its file, role, step and the metrics that identify it."""
    keep = ("student", "ablations", "meta_tracker", "method", "paper_method", "distill_steps", "interactions")
    return {
        "tracker": f"{zoo.root.as_posix()}/{entry.file}",
        "step": entry.step,
        "tracker_metrics": {k: entry.metrics[k] for k in keep if k in (entry.metrics or {})},
    }


#: The tracker names :func:`resolve_tracker` knows (besides the path of an SB3 ``.zip``); the first
#: three read a pool.
TRACKER_NAMES = ("meta", "student", "latest", "follower", "planner", "random", *PASSIVE_TRACKERS, ORACLE)
#: The two-stage trackers driven by the follow controller (one tuned controller for all of them).
FOLLOW_TRACKERS = ("nanotrack", ORACLE)
#: Their labels in tables and plots.
LABELS = {
    "meta": "meta tracker",
    "student": "student",
    "latest": "latest tracker",
    "follower": "privileged follower",
    "planner": "privileged planner",
    "random": "random",
    **{name: f"{name.upper()} + box controller" for name in PASSIVE_TRACKERS},
    "nanotrack": "NanoTrack + follow controller",
    ORACLE: "oracle box + follow controller (privileged)",
}
#: Where ``python -m sb3_avt.baselines.tune`` writes the two-stage trackers' gains.
DEFAULT_GAINS = Path("results/baselines/gains.json")
#: ``algo`` of :func:`resolve_tracker` for a ``.zip``: the SB3 algorithm the file must hold.
ALGORITHMS = {"auto": None, "ppo": "PPO", "recurrent_ppo": "RecurrentPPO"}


@dataclass(frozen=True)
class ResolvedTracker:
    """A tracker ready to run: a label, what was loaded, an actor per seed, and what it observes.

    Attributes:
        label: its name in tables and plots (``"meta tracker"``, a ``.zip``'s stem).
        description: what was loaded (a pool entry's path, an SB3 file and its algorithm, ...).
        make: a fresh actor for one seed (``random`` draws from it; the others ignore it).
        view: what it reads of a game (observation, image side, range readings).
        method: the paper's method key of a pool entry (:func:`entry_method`), else ``None``.
        spec: plain data that :func:`resolve_tracker_spec` turns into this tracker again in another
            process (the name, the pool's and files' absolute paths and the options), so that a
            Ray task can load it itself instead of receiving a pickled policy.
    """

    label: str
    description: str
    make: Callable[[int], Actor]
    view: TrackerView = TrackerView()
    method: str | None = None
    spec: dict[str, Any] | None = None


def resolve_tracker_spec(spec: dict[str, Any]) -> ResolvedTracker:
    """The tracker of a :attr:`ResolvedTracker.spec`, loaded in this process (e.g. a Ray worker)."""
    options = dict(spec)
    zoo = options.pop("zoo")
    return resolve_tracker(options.pop("name"), Zoo.open(zoo) if zoo is not None else None, **options)


def resolve_tracker(
    name: str,
    zoo: Zoo | None = None,
    *,
    ablations: Sequence[str] = (),
    deterministic: bool = False,
    gains: str | Path = DEFAULT_GAINS,
    algo: str = "auto",
    follow_gains: str | Path = DEFAULT_FOLLOW_GAINS,
    weights: str | Path | None = None,
) -> ResolvedTracker:
    """The tracker called ``name``: one of :data:`TRACKER_NAMES` or the path of an SB3 ``.zip``.

    Args:
        name: ``meta``, ``student`` (``ablations`` picks an ablation's), ``latest`` (of ``zoo``),
            ``follower``, ``planner`` (the follower planning around the map), ``random``, ``csrt`` / ``kcf`` / ``mil`` (the two-stage baselines with the
            tuned ``gains``; each game gets its own passive tracker, initialised on the target's true
            box in the first frame), or a ``.zip`` (PPO or RecurrentPPO; ``algo`` may insist on one).
        zoo: the pool of ``meta``, ``student`` and ``latest``.
        deterministic: SB3 policies take their most likely action.
        follow_gains: the follow controller of ``nanotrack`` and ``oracle``.
        weights: NanoTrack's weights folder (``None``: ``$SB3_AVT_NANOTRACK``, else the shared folder).

    Raises:
        ValueError: an unknown name, a missing file or pool, an ``algo`` the file does not hold;
            ``ZooError`` when the pool lacks the tracker, or for a ``.zip`` the safe loader refuses.
    """
    if name in FOLLOW_TRACKERS:
        tracker = _resolve_follow(name, follow_gains, weights)
    else:
        tracker = _resolve(name, zoo, ablations, deterministic, gains, algo)
    path = Path(name)
    spec = {
        "name": path.resolve().as_posix() if path.suffix == ".zip" else name,
        "zoo": None if zoo is None else zoo.root.resolve().as_posix(),
        "ablations": list(ablations),
        "deterministic": bool(deterministic),
        "gains": Path(gains).resolve().as_posix(),
        "algo": algo,
        "follow_gains": Path(follow_gains).resolve().as_posix(),
        "weights": None if weights is None else Path(weights).resolve().as_posix(),
    }
    return replace(tracker, spec=spec)


def _resolve_follow(name: str, follow_gains: str | Path, weights: str | Path | None) -> ResolvedTracker:
    controller = load_follow_controller(follow_gains)
    TwoStageTrackers(name, controller, weights=weights)  # missing weights: ValueError now
    return ResolvedTracker(
        LABELS[name],
        f"two-stage {name} + follow controller (gains: {Path(follow_gains).as_posix()})",
        lambda seed: TwoStageTrackers(name, controller, weights=weights),
        TrackerView("image", 120),
    )


def _resolve(
    name: str, zoo: Zoo | None, ablations: Sequence[str], deterministic: bool, gains: str | Path, algo: str
) -> ResolvedTracker:
    if name in ("meta", "student", "latest"):
        if zoo is None:
            raise ValueError(f"tracker {name!r} is a pool's: give the pool (--zoo)")
        entry = tracker_entry(zoo, name, ablations)
        policy = zoo.load_policy(entry)
        return ResolvedTracker(
            LABELS[name],
            f"{zoo.root.as_posix()}/{entry.file}",
            lambda seed: SB3Actor(policy, deterministic=deterministic),
            TrackerView.of(policy.observation_space),
            entry_method(entry),
        )
    if name == "follower":
        return ResolvedTracker(LABELS[name], "privileged follower", lambda seed: PrivilegedFollower())
    if name == "planner":  # the follower with A* around the episode's walls and obstacles (issue 39)
        return ResolvedTracker(LABELS[name], "privileged planner", lambda seed: PrivilegedPlanner())
    if name == "random":
        return ResolvedTracker(
            LABELS[name], "uniform random", lambda seed: RandomActor(np.random.default_rng(seed), NUM_ACTIONS)
        )
    if name in PASSIVE_TRACKERS:
        controller, params = load_gains(gains, name)
        return ResolvedTracker(
            LABELS[name],
            f"two-stage {name} + box controller (gains: {Path(gains).as_posix()})",
            lambda seed: TwoStageTrackers(name, controller, params),
            TrackerView("image", 120),
        )
    path = Path(name)
    if not path.is_file():
        if path.suffix == ".zip":
            raise ValueError(f"tracker {name!r}: no such file")
        raise ValueError(
            f"unknown tracker {name!r}; valid: {', '.join(TRACKER_NAMES)} or a path to an SB3 .zip"
        )
    if algo not in ALGORITHMS:
        raise ValueError(f"algo={algo!r} unknown; valid: {list(ALGORITHMS)}")
    policy = load_untrusted_policy(path, device="cpu")
    algorithm = sb3_algorithm(policy)
    if ALGORITHMS[algo] not in (None, algorithm):
        raise ValueError(f"--algo {algo}: {path} holds a {type(policy).__name__}, a {algorithm} policy")
    return ResolvedTracker(
        path.stem,
        f"{algorithm} {path}",
        lambda seed: SB3Actor(policy, deterministic=deterministic),
        TrackerView.of(policy.observation_space),
    )
