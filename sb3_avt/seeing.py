"""Does a visual student fail at seeing or at steering? Its maps beside the true target (issue 38).

    python -m sb3_avt.seeing --zoo zoo/meta --out results/seeing
    python -m sb3_avt.seeing --zoo zoo/student_perception --head runs/distill_perception/perception_head.pt \\
        --columns urban:nav-4 parking:nav-2 --episodes 20 --seed 9000000 --out results/student_perception/seeing

Plays held-out episodes (episode ``i`` has env seed ``--seed + i``, the episodes of
``python -m sb3_avt.evaluate`` with the same seeds; Meta-x teams are the latest target and
distractor of ``--opponents``) with the pool's student, sampling its actions as evaluated. For every step it keeps the
frame, the true class map of that frame (drawn for the reader; the student is handed its image
only) and the student's recurrent attention, or with ``--head`` the perception head's target map
from the same ConvLSTM state. A step scores whether the map's peak cell holds target pixels; a
failed episode is a failure of *seeing* when the peak was on the target in under half of the steps
the target was in view, of *steering* otherwise. Writes, in ``--out``, a picture per column (the
failures first), ``seeing.json`` (every episode's scores) and ``seeing.md`` (the table).
"""

from __future__ import annotations

import sys

from sb3_avt.stages.seeing import make_parser, run


def main(argv: list[str] | None = None) -> dict:
    """Parse, check, replay, draw; returns the table and the episodes' scores."""
    parser = make_parser(__doc__)
    return run(parser, parser.parse_args(argv), argv)


if __name__ == "__main__":
    main(sys.argv[1:])
