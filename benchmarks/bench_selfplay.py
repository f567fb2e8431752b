"""Interactions per second of each kind of meta-stage phase, at the paper preset's settings.

    python benchmarks/bench_selfplay.py --zoo zoo/meta --repeats 2

Each phase kind is set up as ``AlternatingSelfPlay`` / ``TrackerFinetuner`` set it up: the learner
is the pool's latest self-play snapshot of its role with the preset's PPO settings, in the preset's
8 games with 0..4 distractors; the tracker phase faces target-distractor teams drawn from the pool
(``mostly_latest``), fine-tuning draws them uniformly, and the target and distractor phases face
the other roles' latest snapshots as fixed opponents. An interaction is one game step, whatever
the number of learner slots (a distractor learner has four per game). To compare two revisions,
run this file against each (``PYTHONPATH=<other checkout>``) on the same pool, back to back.
What the grouped opponents' pass saves: ``--phases finetune tracker --unbatched`` against the same
without ``--unbatched``.
"""

from __future__ import annotations

import argparse
import time

from sb3_avt.common.actors import SB3Actor
from sb3_avt.common.machine import describe_cpu
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.pool.zoo import Zoo
from sb3_avt.selfplay.config import MetaConfig
from sb3_avt.selfplay.normalize import ReturnNormalizer
from sb3_avt.selfplay.opponents import PoolOpponents
from sb3_avt.selfplay.vec_env import FixedOpponents, SelfPlayVecEnv

PHASES = ("tracker", "target", "distractor", "finetune")


def _latest(zoo: Zoo, role: str):
    return max((e for e in zoo.entries(role) if not e.metrics.get("meta_tracker")), key=lambda e: e.step)


def measure(
    zoo: Zoo, config: MetaConfig, phase: str, interactions: int, seed: int, batched: bool = True
) -> float:
    """Game steps per second of one phase kind, after a warm-up rollout (``batched=False``: pool
    opponents make one SB3 call per snapshot instead of the grouped ``SnapshotBank`` pass)."""
    role = "tracker" if phase == "finetune" else phase
    ppo = config.ppo(role)
    if phase in ("tracker", "finetune"):
        strategy = config.finetune.strategy if phase == "finetune" else config.selfplay.strategy
        opponents = PoolOpponents(zoo, strategy, batched=batched)
    else:
        opponents = FixedOpponents(
            {
                r: SB3Actor(zoo.load_policy(_latest(zoo, r)))
                for r in ("tracker", "target", "distractor")
                if r != role
            }
        )
    games = config.finetune.num_games if phase == "finetune" else config.selfplay.num_games
    env = SelfPlayVecEnv(
        config.game.env_config(),
        role,
        opponents,
        num_games=games,
        seed=seed,
        normalizer=ReturnNormalizer(gamma=ppo.gamma),
    )
    overrides = {"n_steps": ppo.n_steps, "batch_size": ppo.batch_size}
    if phase == "finetune":
        overrides["learning_rate"] = config.finetune.learning_rate
    try:
        model = zoo.load(_latest(zoo, role), env=env, **overrides)
        model.tensorboard_log = None
        slots = env.num_envs // games
        model.learn(ppo.n_steps * env.num_envs)  # warm-up: snapshots loaded, first rollout and update
        start = time.perf_counter()
        model.learn(interactions * slots, reset_num_timesteps=False)
        return interactions / (time.perf_counter() - start)
    finally:
        env.close()


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--zoo", default="zoo/meta")
    parser.add_argument("--phases", nargs="+", choices=PHASES, default=list(PHASES))
    parser.add_argument("--interactions", type=int, default=16384, help="game steps measured per phase")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--label", default="this checkout", help="row label (e.g. the revision)")
    parser.add_argument(
        "--unbatched",
        action="store_true",
        help="pool opponents without the SnapshotBank (one SB3 call per snapshot), to measure what it saves",
    )
    args = parser.parse_args()
    print(f"machine: {describe_cpu()}")  # figures compare only on the same processor
    configure_torch(1)
    zoo = Zoo.open(args.zoo)
    config = MetaConfig.from_preset("paper")
    rates = {
        p: [
            measure(zoo, config, p, args.interactions, seed=1 + r, batched=not args.unbatched)
            for r in range(args.repeats)
        ]
        for p in args.phases
    }
    print(
        f"pool {args.zoo}: {len(zoo.entries('target'))} target snapshots; {args.interactions} interactions a phase\n"
    )
    print("| revision | " + " | ".join(args.phases) + " |\n|---|" + "---|" * len(args.phases))
    print(
        f"| {args.label} | "
        + " | ".join(" / ".join(f"{x:.0f}" for x in rates[p]) for p in args.phases)
        + " |"
    )


if __name__ == "__main__":
    main()
