"""Throughput of stock ``RecurrentPPO`` versus the fused-LSTM policy on the meta tracker's env.

Both runs use the same hyper-parameters, seed and env (the tracker learns in Nav with 0..4 scripted
distractors, grounded-state observations, the meta-policy network) and run back to back in one
process, so a shared machine loads both alike. Printed per variant: env steps/s over the whole
``learn`` call, the time spent in ``train()`` (the PPO update) and in the rest (rollouts), and the
ratios fast / stock.

Example:
    python benchmarks/bench_recurrent.py --timesteps 8192 --n-envs 4 --repeats 2
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass

import torch as th
from sb3_contrib import RecurrentPPO
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_avt.common.machine import describe_cpu
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.envs import SingleAgentEnv, parallel_env
from sb3_avt.policies.fast_recurrent import FastMultiInputLstmPolicy
from sb3_avt.policies.meta import meta_policy_kwargs


@dataclass
class Timing:
    """Wall-clock figures of one ``learn`` call."""

    name: str
    timesteps: int
    total_s: float
    train_s: float

    @property
    def steps_per_s(self) -> float:
        return self.timesteps / self.total_s

    @property
    def rollout_s(self) -> float:
        return self.total_s - self.train_s


def make_env(n_envs: int, seed: int) -> DummyVecEnv:
    """The meta tracker's training env: tracker role, scripted target and 0..4 distractors."""

    def factory() -> SingleAgentEnv:
        return SingleAgentEnv(
            parallel_env(num_distractors=(0, 4), scripted=("target", "distractor")), "tracker"
        )

    venv = DummyVecEnv([factory] * n_envs)
    venv.seed(seed)
    return venv


def run(name: str, policy: str | type, args: argparse.Namespace) -> Timing:
    """Train one variant for ``args.timesteps`` and time it."""
    env = make_env(args.n_envs, args.seed)
    model = RecurrentPPO(
        policy,
        env,
        n_steps=args.n_steps,
        batch_size=args.batch_size,
        n_epochs=args.n_epochs,
        learning_rate=1e-3,
        gamma=0.9,
        ent_coef=0.01,
        policy_kwargs=meta_policy_kwargs("tracker"),
        seed=args.seed,
        device="cpu",
    )
    train_s = 0.0
    stock_train = model.train

    def timed_train() -> None:
        nonlocal train_s
        start = time.perf_counter()
        stock_train()
        train_s += time.perf_counter() - start

    model.train = timed_train  # type: ignore[method-assign]
    start = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    total_s = time.perf_counter() - start
    env.close()
    return Timing(name, model.num_timesteps, total_s, train_s)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=8192, help="env steps per variant and repeat")
    parser.add_argument("--n-envs", type=int, default=4, help="parallel envs (the paper's 4 A3C workers)")
    parser.add_argument("--n-steps", type=int, default=512, help="rollout length per env")
    parser.add_argument("--batch-size", type=int, default=128, help="minibatch size")
    parser.add_argument("--n-epochs", type=int, default=4, help="PPO epochs per rollout")
    parser.add_argument("--repeats", type=int, default=1, help="pairs of runs; the order alternates")
    parser.add_argument("--seed", type=int, default=0, help="seed of every run")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    args = parser.parse_args()
    print(f"machine: {describe_cpu()}")  # figures compare only on the same processor
    configure_torch(args.threads)

    variants: list[tuple[str, str | type]] = [
        ("stock", "MultiInputLstmPolicy"),
        ("fast", FastMultiInputLstmPolicy),
    ]
    timings: dict[str, list[Timing]] = {name: [] for name, _ in variants}
    for repeat in range(args.repeats):
        for name, policy in variants if repeat % 2 == 0 else variants[::-1]:
            timings[name].append(run(name, policy, args))

    print(
        f"timesteps={args.timesteps} n_envs={args.n_envs} n_steps={args.n_steps} "
        f"batch_size={args.batch_size} n_epochs={args.n_epochs} repeats={args.repeats} "
        f"threads={th.get_num_threads()}"
    )
    print(f"{'variant':8s} {'steps/s':>9s} {'total s':>9s} {'train s':>9s} {'rollout s':>9s}")
    for name, runs in timings.items():
        for t in runs:
            print(f"{name:8s} {t.steps_per_s:9.1f} {t.total_s:9.2f} {t.train_s:9.2f} {t.rollout_s:9.2f}")
    stock = statistics.median(t.steps_per_s for t in timings["stock"])
    fast = statistics.median(t.steps_per_s for t in timings["fast"])
    stock_train = statistics.median(t.train_s for t in timings["stock"])
    fast_train = statistics.median(t.train_s for t in timings["fast"])
    print(
        f"speed-up (medians): total throughput x{fast / stock:.2f}, "
        f"train phase x{stock_train / fast_train:.2f}"
    )


if __name__ == "__main__":
    main()
