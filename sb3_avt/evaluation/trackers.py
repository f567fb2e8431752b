"""Which tracker of a pool to evaluate, the observation it reads, and the method it stands for.

A pool holds several kinds of tracker entries: the meta stage's self-play snapshots and its
fine-tuned meta tracker (``metrics["meta_tracker"]``), distilled students (``metrics["student"]``,
with ``metrics["ablations"]`` naming the paper's ablation a run made, empty for the full method),
and the visual RL baselines' trackers (``metrics["method"]``: ``sarl``, ``sarl+``, ``advat``,
``advat+``, ``no_teacher``). These helpers pick one by kind and say which row of the paper's
tables its results fill (a key of :data:`sb3_avt.evaluation.paper.METHODS`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from gymnasium import spaces

from sb3_avt.evaluation.meta import meta_tracker_entry
from sb3_avt.evaluation.paper import method_of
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


def observation_of(space: spaces.Space) -> tuple[str, int]:
    """The env's ``observation`` argument and image side that a policy observing ``space`` needs.

    Raises:
        ValueError: a space that is neither the grounded state, an image, nor both.
    """
    if isinstance(space, spaces.Dict):
        if "image" not in space.spaces:
            return "state", 120
        return "both", int(space["image"].shape[0])
    if isinstance(space, spaces.Box) and len(space.shape) == 3:
        return "image", int(space.shape[0])
    raise ValueError(
        f"a model observing {space} cannot track here; valid: the grounded state, an image, or both"
    )


def describe(zoo: Zoo, entry: Entry) -> dict[str, Any]:
    """What a results file records of the tracker: its file, role, step and the metrics that identify it."""
    keep = ("student", "ablations", "meta_tracker", "method", "paper_method", "distill_steps", "interactions")
    return {
        "tracker": f"{zoo.root.as_posix()}/{entry.file}",
        "step": entry.step,
        "tracker_metrics": {k: entry.metrics[k] for k in keep if k in (entry.metrics or {})},
    }
