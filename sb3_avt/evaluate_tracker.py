"""Evaluate one pool tracker in the columns of the paper's tables (the student, an ablation, a visual RL baseline).

    python -m sb3_avt.evaluate_tracker --zoo zoo/meta --tracker student --out results/student
    python -m sb3_avt.evaluate_tracker --zoo zoo/meta --tracker student --ablation no_attention \\
        --out results/ablations
    python -m sb3_avt.evaluate_tracker --zoo zoo/baselines/sarl --tracker latest --opponents zoo/meta \\
        --out results/visual_rl
    python -m sb3_avt.evaluate_tracker --zoo zoo/meta --tracker meta --tables transfer --out results/transfer

``--tracker`` picks the pool entry: ``meta`` (the fine-tuned meta tracker), ``student`` (the latest
distilled student; ``--ablation no_curriculum`` / ``no_attention`` picks that ablation's run) or
``latest`` (the pool's latest tracker, e.g. a visual RL baseline's pool). It is loaded from its
parameters only (never unpickled) and reads what its observation space says: the grounded state,
or the rendered camera at its own image size. ``--tables`` (default: the tables the paper lists the
method in) gives the columns: ``simple_room`` (Nav-0..4), ``ablation`` (Nav-4, Meta-2), ``transfer``
(Urban City Nav-4, Parking Lot Nav-2). Meta-x teams are drawn uniformly from ``--opponents``
(default: the tracker's pool) every episode. Ten games run side by side; episodes are seeded from
``--seed`` and actions are sampled, as the SPEC evaluates. ``--backend ray`` runs every column as
a Ray task (one CPU each, on this machine or the cluster at ``--ray-address``) with the same
episodes and seeds; this process writes the files as the columns finish.

Writes ``<out>/<method>_<scene>.json`` per scene (rewritten after every setting; a rerun with the
same tracker and rules skips the settings it holds and adds the others, ``--redo`` evaluates all
again; run one process per scene file), with the method the report files the rows under: ``ours``,
``no_curriculum``, ``no_attention``, ``sarl``, ``sarl_plus``, ... taken from the entry's metrics,
or ``--method`` (any other name makes rows of their own). ``--budget LABEL`` files them as the
method trained at a budget other than the paper's: rows of their own in the method's tables, named
with the label (``w/o teacher-student learning, cpu budget (77 min)``), beside the paper's row.
Then ``python -m sb3_avt.report --results results`` lays them beside the paper's figures.
"""

from __future__ import annotations

import sys

from sb3_avt.stages.tracker_columns import make_parser, run


def main(argv: list[str] | None = None) -> dict:
    """Parse, pick and load the tracker, evaluate its columns, print the tables; returns the rows."""
    parser = make_parser(__doc__)
    return run(parser, parser.parse_args(argv), argv)


if __name__ == "__main__":
    main(sys.argv[1:])
