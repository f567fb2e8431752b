"""``sb3-avt STAGE [ARGS]``: the console script, one sub-command per entry point.

``sb3-avt distill --preset cpu`` is ``python -m sb3_avt.distill --preset cpu``: the stage's module
runs as ``__main__`` with the remaining arguments, so its options, messages and exit statuses are
the same either way. ``sb3-avt --help`` lists the stages.
"""

from __future__ import annotations

import runpy
import sys

#: sub-command -> (module run as ``__main__``, one line on what it does)
STAGES: dict[str, tuple[str, str]] = {
    "train-meta": ("sb3_avt.train_meta", "stage 2: meta policies by alternating self-play"),
    "finetune-tracker": ("sb3_avt.finetune_tracker", "stage 2: fine-tune the meta tracker"),
    "distill": ("sb3_avt.distill", "stage 3: the visual student by DAgger from the meta tracker"),
    "train-baseline": ("sb3_avt.train_baseline", "end-to-end visual RL baselines (SARL, AD-VAT, ...)"),
    "tune-baselines": ("sb3_avt.baselines.tune", "the two-stage baselines' box-controller gains"),
    "evaluate": ("sb3_avt.evaluate", "one tracker in chosen settings"),
    "evaluate-meta": ("sb3_avt.evaluate_meta", "the meta policies' tables"),
    "evaluate-tracker": ("sb3_avt.evaluate_tracker", "a visual tracker's rows of the paper's tables"),
    "evaluate-baselines": ("sb3_avt.evaluate_baselines", "the two-stage baselines' rows"),
    "adversarial-test": ("sb3_avt.adversarial_test", "adversarial testing of trackers"),
    "report": ("sb3_avt.report", "regenerate results/README.md from the result files"),
    "curves": ("sb3_avt.reporting.curves", "tensorboard scalars of runs as a picture"),
    "demo": ("sb3_avt.demo", "a first-person video of the shipped tracker"),
    "jobs": ("sb3_avt.jobs", "stage runs from a jobs file, in order or as Ray tasks"),
}


def usage() -> str:
    width = max(map(len, STAGES))
    lines = ["usage: sb3-avt STAGE [ARGS ...]   (sb3-avt STAGE --help for a stage's options)", "", "stages:"]
    lines += [f"  {name:<{width}}  {what}" for name, (_, what) in STAGES.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else list(argv)
    if not args or args[0] in ("-h", "--help"):
        print(usage())
        raise SystemExit(0 if args else 2)
    name, rest = args[0], args[1:]
    if name not in STAGES:
        print(f"sb3-avt: unknown stage {name!r}; valid: {', '.join(STAGES)}", file=sys.stderr)
        raise SystemExit(2)
    module = STAGES[name][0]
    sys.argv = [f"sb3-avt {name}", *rest]
    runpy.run_module(module, run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    main()
