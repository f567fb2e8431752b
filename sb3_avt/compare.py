"""Two results files side by side: AR, SR (or other metrics) of A and B, their difference and its
standard error, per scene and setting both files hold.

    python -m sb3_avt.compare results/meta/meta_tracker.json runs/lever/eval_contact.json
    python -m sb3_avt.compare results/student/nav.json results/baselines_cpu/sarl_nav.json \
        --labels student SARL --metrics AR SR lost

A and B are independent samples, so the difference's standard error is sqrt(se_A^2 + se_B^2);
``z`` is the difference in those units. It reads the files as ``python -m sb3_avt.report`` does
(``evaluate``'s and ``evaluate_meta``'s tables) and trains or plays nothing.
"""

from __future__ import annotations

from sb3_avt.stages.compare import make_parser, run


def main(argv: list[str] | None = None) -> str:
    parser = make_parser(__doc__)
    return run(parser, parser.parse_args(argv), argv)


if __name__ == "__main__":
    main()
