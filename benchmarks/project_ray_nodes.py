"""A paper-preset distillation (2M DAgger steps) on N nodes with Ray samplers, projected from the
figures measured on this machine (issue 17). Arithmetic only: nothing is run.

The inputs default to the figures in BENCHMARKS.md, each with the benchmark it came from:

- ``--sampler-ms 28.1``: process CPU milliseconds per collected step of a paper-preset sampler,
  student acting (``bench_distill.py --preset paper``, the projection of the paper budget);
- ``--update-s 4.70``: CPU seconds of one paper-network learner update on one core (same);
- ``--assembly-ms 51.6``: CPU milliseconds to assemble an update's batch, which stays on the
  learner node's CPU even with a GPU learner (``bench_distill.py``);
- ``--ray-factor 0.899``: Ray actors' sampler throughput as a share of local processes' on one
  machine (98.1 / 109.1 steps/s, ``bench_ray_samplers.py``);
- ``--episode-kb-per-step 5``: compressed frames shipped per collected step (about 0.5 MB per
  100-step episode, ``bench_ray_samplers.py``);
- ``--params 5.3e6``: the paper student's parameters (float32), published every ``--publish-every``
  20 updates to each node once (one ``ray.put``, read by every actor on a node).

Each node is this machine's kind (``--cores 2``). The learner is one process on the first node:
with a CPU learner it holds one core, the samplers the rest; the update count is the ratio's
minimum (``min_updates_per_step`` 0.005, 10,000 updates; set ``learner.max_updates_per_step`` to it
too, else the post-collection tail trains up to the maximum). With a GPU learner the updates run at
the maximum ratio (0.02, 40,000) and their GPU time is not known (no GPU was lent): its rows are
lower bounds set by the samplers and the batch assembly. Network transfer time is left out (not
measured across a network); the volumes are printed so that it can be judged for a given link.

Usage:
    python benchmarks/project_ray_nodes.py [--nodes 1 2 4 8 16] [--cores 2] [--steps 2000000]
"""

from __future__ import annotations

import argparse


def project(args: argparse.Namespace, nodes: int) -> dict[str, float]:
    """Hours of wall clock for a CPU and a GPU learner, and the data moved, on ``nodes`` nodes."""
    sampling_cpu_h = args.steps * args.sampler_ms / 1000 / 3600 / args.ray_factor
    cpu_updates = args.steps * args.min_ratio
    gpu_updates = args.steps * args.max_ratio
    cpu_learner_h = cpu_updates * (args.update_s + args.assembly_ms / 1000) / 3600
    sampler_cores = nodes * args.cores - 1  # the learner keeps one core of the first node
    cpu_h = max(sampling_cpu_h / sampler_cores, cpu_learner_h)
    gpu_h = max(sampling_cpu_h / sampler_cores, gpu_updates * args.assembly_ms / 1000 / 3600)
    episodes_gb = args.steps * args.episode_kb_per_step / 1e6
    params_gb = gpu_updates / args.publish_every * args.params * 4 / 1e9 * nodes
    return {
        "sampler_cores": sampler_cores,
        "cpu_h": cpu_h,
        "cpu_bound": "learner" if cpu_learner_h >= sampling_cpu_h / sampler_cores else "samplers",
        "gpu_h": gpu_h,
        "episodes_gb": episodes_gb,
        "params_gb": params_gb,
    }


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python benchmarks/project_ray_nodes.py", description=__doc__)
    p.add_argument("--nodes", type=int, nargs="+", default=[1, 2, 4, 8, 16])
    p.add_argument("--cores", type=int, default=2, help="cores per node (this machine: 2)")
    p.add_argument("--steps", type=int, default=2_000_000, help="DAgger steps (the paper: 2M)")
    p.add_argument("--sampler-ms", type=float, default=28.1)
    p.add_argument("--update-s", type=float, default=4.70)
    p.add_argument("--assembly-ms", type=float, default=51.6)
    p.add_argument("--ray-factor", type=float, default=0.899)
    p.add_argument("--episode-kb-per-step", type=float, default=5.0)
    p.add_argument("--params", type=float, default=5.3e6)
    p.add_argument("--publish-every", type=int, default=20)
    p.add_argument("--min-ratio", type=float, default=0.005, help="min_updates_per_step")
    p.add_argument("--max-ratio", type=float, default=0.02, help="max_updates_per_step")
    args = p.parse_args(argv)
    bad = [n for n in args.nodes if n < 1]
    if bad or args.cores < 1 or (args.cores == 1 and 1 in args.nodes):
        p.error(f"--nodes {args.nodes} --cores {args.cores}: valid: nodes >= 1 and at least 2 cores in all")
    print(
        "| nodes | sampler cores | CPU learner (10,000 updates) | GPU learner (40,000 updates, lower bound) "
        "| episodes to the learner | parameters to the nodes (GPU learner) |"
    )
    print("|---|---|---|---|---|---|")
    for n in args.nodes:
        r = project(args, n)
        print(
            f"| {n} | {r['sampler_cores']} | {r['cpu_h']:.1f} h ({r['cpu_bound']}) | {r['gpu_h']:.1f} h "
            f"| {r['episodes_gb']:.0f} GB | {r['params_gb']:.0f} GB |"
        )


if __name__ == "__main__":
    main()
