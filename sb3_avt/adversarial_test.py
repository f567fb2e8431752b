"""Adversarial testing: freeze a tracker, let the target and distractors learn to beat it (SPEC section 6).

    python -m sb3_avt.adversarial_test --tracker meta --tracker follower --zoo zoo/meta
    python -m sb3_avt.adversarial_test --tracker runs/student.zip --interactions 50000 --seeds 0 1
    python -m sb3_avt.adversarial_test --tracker kcf --tracker csrt --out results/adversarial_two_stage
    python -m sb3_avt.adversarial_test --combine results/adversarial results/adversarial_two_stage \
        --out results/adversarial_all                                   # one plot of both runs
    python -m sb3_avt.adversarial_test --preset quick --out results/adversarial_quick   # seconds

The target and distractors start from the pool's latest meta policies and learn for
``interactions`` (default 100K) in alternating phases, one run per seed (default 0 1 2); the
tracker is frozen. Trackers (``--tracker``, repeatable, all in one plot): ``meta`` (the pool's
fine-tuned meta tracker), ``student`` (the pool's latest distilled visual student), ``follower``
(the privileged hand-written follower), ``random``, ``csrt`` / ``kcf`` / ``mil`` (the two-stage
baselines with the gains of ``--gains``, standing in for the paper's DiMP and ATOM), or the path of
an SB3 ``.zip`` (PPO or RecurrentPPO; read from plain data and tensors only, never unpickled:
:func:`sb3_avt.pool.untrusted.load_untrusted_policy`). Image trackers get the game's rendered
camera; the adversaries always learn from the grounded state.

Writes to ``--out``: ``adversarial.json`` (config, command, every seed's curve, the binned mean and
SEM), ``adversarial.png`` (the tracker's reward curve, mean and SEM over seeds, one line per
tracker) and ``README.md`` (start vs final reward per tracker). The JSON is rewritten after each
seed, so an interrupted run keeps what it finished.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sb3_avt.baselines.box_controller import load_gains
from sb3_avt.baselines.two_stage import PASSIVE_TRACKERS, TwoStageTrackers
from sb3_avt.common.actors import Actor, RandomActor, SB3Actor
from sb3_avt.common.cli import add_config_arguments, command_line, load_config
from sb3_avt.common.config_io import git_revision, to_dict, write_atomic
from sb3_avt.common.tables import value_se
from sb3_avt.envs.constants import NUM_ACTIONS
from sb3_avt.evaluation.adversarial import (
    AdversarialConfig,
    AdversarialCurve,
    CurveSummary,
    aggregate,
    curve_grid,
    one_per_agent,
    plot_curves,
    run_seeds,
)
from sb3_avt.evaluation.meta import meta_tracker_entry
from sb3_avt.evaluation.report import write_json
from sb3_avt.evaluation.trackers import observation_of, student_entry
from sb3_avt.policies.follower import PrivilegedFollower
from sb3_avt.pool.shipped import resolve_pool
from sb3_avt.pool.untrusted import load_untrusted_policy, sb3_algorithm
from sb3_avt.pool.zoo import Zoo

TRACKERS = ("meta", "student", "follower", "random", *PASSIVE_TRACKERS)
LABELS = {
    "meta": "meta tracker",
    "student": "student",
    "follower": "privileged follower",
    "random": "random",
    **{name: f"{name.upper()} + box controller" for name in PASSIVE_TRACKERS},
}
RESULTS, PLOT, REPORT = "adversarial.json", "adversarial.png", "README.md"
DEFAULT_GAINS = Path("results/baselines/gains.json")


@dataclass(frozen=True)
class FrozenTracker:
    """A tracker to test: a label, an actor per seed, and what it observes."""

    label: str
    description: str
    make: Callable[[int], Actor]
    observation: str = "state"
    image_size: int = 120


def resolve_tracker(name: str, zoo: Zoo, gains: Path = DEFAULT_GAINS) -> FrozenTracker:
    """The tracker called ``name``: one of :data:`TRACKERS` or a path to an SB3 ``.zip``.

    A two-stage tracker (``csrt``, ``kcf``, ``mil``) takes its tuned gains and OpenCV parameters from
    ``gains`` (``python -m sb3_avt.baselines.tune``) and reads the 120x120 camera; each game gets its
    own passive tracker, initialised on the target's true box in the first frame.

    Raises:
        ValueError: for an unknown name or a missing file; ``ZooError`` when the pool lacks it, or
            for a ``.zip`` the safe loader refuses.
    """
    if name == "meta":
        entry = meta_tracker_entry(zoo)
        policy = zoo.load_policy(entry)
        return FrozenTracker(LABELS[name], f"{zoo.root}/{entry.file}", lambda seed: SB3Actor(policy))
    if name == "student":
        entry = student_entry(zoo)
        policy = zoo.load_policy(entry)
        observation, size = observation_of(policy.observation_space)
        return FrozenTracker(
            LABELS[name], f"{zoo.root}/{entry.file}", lambda seed: SB3Actor(policy), observation, size
        )
    if name == "follower":
        return FrozenTracker(
            LABELS[name], "privileged follower", lambda seed: one_per_agent(PrivilegedFollower)
        )
    if name in PASSIVE_TRACKERS:
        controller, params = load_gains(gains, name)
        return FrozenTracker(
            LABELS[name],
            f"two-stage {name} + box controller (gains: {gains})",
            lambda seed: TwoStageTrackers(name, controller, params),
            "image",
            120,
        )
    if name == "random":
        return FrozenTracker(
            LABELS[name], "uniform random", lambda seed: RandomActor(np.random.default_rng(seed), NUM_ACTIONS)
        )
    path = Path(name)
    if path.suffix != ".zip":
        raise ValueError(f"unknown tracker {name!r}; valid: {', '.join(TRACKERS)} or a path to an SB3 .zip")
    if not path.is_file():
        raise ValueError(f"tracker {name!r}: no such file")
    policy = load_untrusted_policy(path, device="cpu")
    observation, size = observation_of(policy.observation_space)
    return FrozenTracker(
        path.stem, f"{sb3_algorithm(policy)} {path}", lambda seed: SB3Actor(policy), observation, size
    )


def _fmt(mean: float | None, sem: float | None = None, digits: int = 1, n: int | None = None) -> str:
    return value_se(mean, f"{{:.{digits}f}}", sem)


def _mean(values: np.ndarray) -> float | None:
    return float(np.mean(values)) if len(values) else None


def write_report(out: Path, payload: dict[str, Any]) -> str:
    """``README.md`` and the plot from the results ``payload``; returns the Markdown."""
    config = payload["config"]
    summaries = {
        name: CurveSummary.from_dict(t["summary"]) for name, t in payload["trackers"].items() if t["curves"]
    }
    if summaries:
        title = f"Adversarial testing (target + {config['num_distractors']} distractors)"
        plot_curves(summaries, title=title).savefig(out / PLOT, dpi=110)
    lines = [
        "# Adversarial testing",
        "",
        f"`{payload['command']}` (git `{payload['git_revision']}`). The tracker is frozen; the target and "
        f"{config['num_distractors']} distractors start from the pool `{payload['zoo']}`'s latest meta "
        f"policies and learn for {config['interactions']:,} interactions in alternating "
        f"{config['phase_interactions']:,}-interaction phases ({' / '.join(config['order'])}), "
        f"seeds {config['seeds']}. Each point of the curve: {config['eval_episodes']} episodes per seed against "
        f"the adversaries as they are then (learning paused), before learning and every "
        f"{config['eval_every']:,} interactions; start: before learning, final: after "
        f"{config['interactions']:,}. Rewards are the tracker's episode returns, mean ± SEM over seeds "
        "(drop: start - final, paired by seed); SR pooled over seeds' episodes; interactions/s: learning "
        "interactions per second of learning (evaluations excluded).",
        "",
        f"![reward curve]({PLOT})",
        "",
        "| tracker | start reward | final reward | drop | start SR | final SR | seeds | interactions/s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, t in payload["trackers"].items():
        if not t["curves"]:
            continue
        row = t["table"]
        lines.append(
            f"| {name} | {_fmt(**row['start'])} | {_fmt(**row['final'])} | {_fmt(**row['drop'])} | "
            f"{_fmt(t['success']['start'], digits=2)} | {_fmt(t['success']['final'], digits=2)} | "
            f"{len(t['curves'])} | {_fmt(t['interactions_per_s'], digits=0)} |"
        )
    lines += ["", "Per seed (mean return of the seed's evaluation episodes):", ""]
    lines += [
        "| tracker | seed | start reward | final reward | start SR | final SR |",
        "|---|---|---|---|---|---|",
    ]
    for name, t in payload["trackers"].items():
        for c in t["curves"]:
            x, y, ok = (np.asarray(c[k]) for k in ("interactions", "returns", "success"))
            first, last = x == 0, x == config["interactions"]
            lines.append(
                f"| {name} | {c['seed']} | {_fmt(_mean(y[first]))} | {_fmt(_mean(y[last]))} | "
                f"{_fmt(_mean(ok[first]), digits=2)} | {_fmt(_mean(ok[last]), digits=2)} |"
            )
    lines += [
        "",
        "Trackers: " + "; ".join(f"{n}: `{t['description']}`" for n, t in payload["trackers"].items()),
    ]
    if payload.get("combined_from"):
        lines += ["", "Combined from the runs (same config and pool):", ""]
        lines += [
            f"- `{r['folder']}`: `{r['command']}` (git `{r['git_revision']}`)"
            for r in payload["combined_from"]
        ]
    text = "\n".join(lines) + "\n"
    write_atomic(out / REPORT, text)
    return text


def _success(curves: list[AdversarialCurve], config: AdversarialConfig) -> dict[str, float | None]:
    """Success rate of the evaluation episodes before and after learning, pooled over seeds."""
    pairs = [(x, s) for c in curves for x, s in zip(c.interactions, c.success, strict=True)]
    start = [s for x, s in pairs if x == 0]
    final = [s for x, s in pairs if x == config.interactions]
    return {
        "start": float(np.mean(start)) if start else None,
        "final": float(np.mean(final)) if final else None,
    }


def _tracker_result(
    tracker: FrozenTracker, curves: list[AdversarialCurve], config: AdversarialConfig
) -> dict:
    result: dict[str, Any] = {
        "description": tracker.description,
        "observation": tracker.observation,
        "curves": [c.to_dict() for c in curves],
    }
    if curves:
        summary = aggregate(curves, curve_grid(config.interactions, config.eval_every))
        wall = sum(c.wall_s for c in curves)
        result.update(
            summary=summary.to_dict(),
            table=summary.table_row(),
            success=_success(curves, config),
            interactions_per_s=config.interactions * len(curves) / wall if wall > 0 else None,
        )
    return result


def _run_tracker(
    label: str,
    tracker: FrozenTracker,
    zoo: Zoo,
    config: AdversarialConfig,
    payload: dict[str, Any],
    out: Path,
    progress: bool,
) -> None:
    """Every seed of one tracker; ``payload`` is updated and written to ``out`` after each seed."""
    curves: list[AdversarialCurve] = []

    def save(curve: AdversarialCurve) -> None:
        curves.append(curve)
        payload["trackers"][label] = _tracker_result(tracker, curves, config)
        write_json(out / RESULTS, payload)

    run_seeds(
        tracker.make,
        zoo,
        config,
        tracker.observation,
        tracker.image_size,
        progress=progress,
        desc=label,
        on_curve=save,
    )


def combine(folders: list[Path], command: str) -> dict[str, Any]:
    """One payload of the trackers of several runs' ``adversarial.json`` (for one plot).

    Raises:
        ValueError: a folder without results, runs of different configs or pools, or one tracker
            label in two runs.
    """
    payloads = []
    for folder in folders:
        path = folder / RESULTS
        if not path.is_file():
            raise ValueError(
                f"{folder}: no {RESULTS}; valid: folders written by python -m sb3_avt.adversarial_test"
            )
        payloads.append(json.loads(path.read_text()))
    first = payloads[0]
    trackers: dict[str, Any] = {}
    for folder, payload in zip(folders, payloads, strict=True):
        if payload["config"] != first["config"] or payload["zoo"] != first["zoo"]:
            raise ValueError(
                f"{folder} ran another config or pool than {folders[0]}: their curves do not compare"
            )
        clash = sorted(set(trackers) & set(payload["trackers"]))
        if clash:
            raise ValueError(f"{folder}: tracker {clash[0]!r} is in two of the runs")
        trackers.update(payload["trackers"])
    return {
        **first,
        "command": command,
        "git_revision": git_revision(),
        "combined_from": [
            {"folder": str(f), "command": p["command"], "git_revision": p["git_revision"]}
            for f, p in zip(folders, payloads, strict=True)
        ],
        "trackers": trackers,
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(
        prog="python -m sb3_avt.adversarial_test",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--tracker",
        dest="trackers",
        action="append",
        metavar="NAME",
        help=f"{' | '.join(TRACKERS)} | PATH.zip; repeatable (default: meta)",
    )
    parser.add_argument("--zoo", default="zoo/meta", help="the pool of meta policies (default: zoo/meta)")
    parser.add_argument(
        "--gains",
        type=Path,
        default=DEFAULT_GAINS,
        help=f"two-stage trackers' gains (default: {DEFAULT_GAINS})",
    )
    add_config_arguments(parser, default_preset="paper", resume=False, example="interactions=20000")
    parser.add_argument("--interactions", type=int, help="adversarial learning interactions per seed")
    parser.add_argument("--seeds", type=int, nargs="+", help="one run per seed")
    parser.add_argument("--out", type=Path, default=Path("results/adversarial"), help="output folder")
    parser.add_argument(
        "--combine",
        type=Path,
        nargs="+",
        metavar="DIR",
        help="run nothing: put the trackers of these runs (same config and pool) in one plot in --out",
    )
    args = parser.parse_args(argv)
    if args.combine:
        try:
            payload = combine(args.combine, command_line("sb3_avt.adversarial_test", argv))
        except ValueError as e:
            parser.error(str(e))
        args.out.mkdir(parents=True, exist_ok=True)
        write_json(args.out / RESULTS, payload)
        print(write_report(args.out, payload))
        return payload
    overrides = list(args.overrides)
    if args.interactions is not None:
        overrides.append(f"interactions={args.interactions}")
    if args.seeds is not None:
        overrides.append(f"seeds={json.dumps(args.seeds)}")
    names = args.trackers or ["meta"]
    config = load_config(parser, AdversarialConfig.from_preset, args.preset, overrides, args.print_config)
    try:
        zoo = Zoo.open(resolve_pool(args.zoo))
        zoo.verify()  # a bad entry fails here, before any episode
        trackers = {}
        for name in names:
            tracker = resolve_tracker(name, zoo, args.gains)
            trackers[tracker.label] = tracker
    except ValueError as e:  # ZooError is a ValueError
        parser.error(str(e))
    command = command_line("sb3_avt.adversarial_test", argv)
    payload: dict[str, Any] = {
        "format_version": 1,
        "command": command,
        "git_revision": git_revision(),
        "zoo": str(args.zoo),
        "config": to_dict(config),
        "trackers": {},
    }
    args.out.mkdir(parents=True, exist_ok=True)
    for label, tracker in trackers.items():
        _run_tracker(label, tracker, zoo, config, payload, args.out, progress=not args.no_progress)
    print(write_report(args.out, payload))
    return payload


if __name__ == "__main__":
    main()
