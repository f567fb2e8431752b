"""Evaluate the meta stage: the meta tracker's table and the curriculum of the pool.

    python -m sb3_avt.evaluate_meta --zoo zoo/meta --out results/meta [--episodes 100]

Writes to ``--out``: ``meta_tracker.json`` (Nav-0..4 and Meta-2, AR / EL / SR, mislead / lost,
Freq), ``curriculum.json`` and ``curriculum.png`` (for pool snapshots at increasing steps: the
snapshot team's distractors in view and the SR of the meta tracker and of the privileged
follower), and ``README.md`` with the tables and the commands that made them. Actions are sampled
from the policies, as the SPEC's evaluation does.

The work splits into parts that can run in separate processes (one core each) and then be
assembled: ``--parts table``, ``--parts curriculum --curriculum-trackers follower`` (needs no meta
tracker, so it can run while the tracker is still being fine-tuned), ``--parts report``.
"""

from __future__ import annotations

from sb3_avt.stages.meta import make_parser, run


def main(argv: list[str] | None = None) -> dict:
    parser = make_parser(__doc__)
    return run(parser, parser.parse_args(argv), argv)


if __name__ == "__main__":
    main()
