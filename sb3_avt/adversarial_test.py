"""Adversarial testing: freeze a tracker, let the target and distractors learn to beat it (SPEC section 6).

    python -m sb3_avt.adversarial_test --tracker meta --tracker follower --zoo zoo/meta
    python -m sb3_avt.adversarial_test --tracker runs/student.zip --interactions 50000 --seeds 0 1
    python -m sb3_avt.adversarial_test --tracker kcf --tracker csrt --out results/adversarial_two_stage
    python -m sb3_avt.adversarial_test --combine results/adversarial results/adversarial_two_stage \
        --out results/adversarial_all                                   # one plot of both runs
    python -m sb3_avt.adversarial_test --preset quick --out results/adversarial_quick   # seconds
    python -m sb3_avt.adversarial_test --tracker meta --tracker kcf --backend ray   # seeds as Ray tasks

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
seed, so an interrupted run keeps what it finished. ``--backend ray`` runs every seed of every
tracker as a Ray task at once (on this machine, or the cluster at ``--ray-address``); each seed's
curve is the one a local run gives.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from sb3_avt.common.cli import add_backend_arguments, add_config_arguments, command_line, load_config
from sb3_avt.evaluation.adversarial import AdversarialConfig
from sb3_avt.evaluation.adversarial_results import RESULTS, combine, new_payload, run_trackers, write_report
from sb3_avt.evaluation.ray_tasks import RaySeedTasks
from sb3_avt.evaluation.report import write_json
from sb3_avt.evaluation.trackers import DEFAULT_GAINS, TRACKER_NAMES, resolve_tracker
from sb3_avt.pool.shipped import resolve_pool
from sb3_avt.pool.zoo import Zoo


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
        help=f"{' | '.join(TRACKER_NAMES)} | PATH.zip; repeatable (default: meta)",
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
    add_backend_arguments(parser, "seeds (the config's threads each)")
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
            tracker = resolve_tracker(name, zoo, gains=args.gains)
            trackers[tracker.label] = tracker
        tasks = RaySeedTasks(zoo.root, args.ray_address) if args.backend == "ray" else None
    except (ValueError, ImportError) as e:  # ZooError is a ValueError
        parser.error(str(e))
    payload = new_payload(command_line("sb3_avt.adversarial_test", argv), str(args.zoo), config)
    print(run_trackers(trackers, zoo, config, payload, args.out, not args.no_progress, tasks))
    return payload


if __name__ == "__main__":
    main()
