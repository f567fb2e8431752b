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

from sb3_avt.stages.adversarial import make_parser, run


def main(argv: list[str] | None = None) -> dict:
    parser = make_parser(__doc__)
    return run(parser, parser.parse_args(argv), argv)


if __name__ == "__main__":
    main()
