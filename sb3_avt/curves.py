"""Training curves of run folders from their tensorboard events, as a picture for a results folder.

    python -m sb3_avt.curves runs/distill --out results/student/training.png
    python -m sb3_avt.curves runs/distill --tags train/kl episode/success --window 20
    python -m sb3_avt.curves runs/a runs/b --labels first second --tags train/kl --x train/updates

The code, and the longer help, is :mod:`sb3_avt.reporting.curves`;
``python -m sb3_avt.reporting.curves`` (the spelling of the commands in ``results/``) is the same.
"""

from __future__ import annotations

import sys

from sb3_avt.reporting.curves import main

if __name__ == "__main__":
    main(sys.argv[1:])
