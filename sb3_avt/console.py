"""``sb3-avt STAGE [ARGS]``: the console script, one sub-command per entry point.

``sb3-avt distill --preset cpu`` is ``python -m sb3_avt.distill --preset cpu``: the stage's module
runs as ``__main__`` with the remaining arguments, so its options, messages and exit statuses are
the same either way. A stage is named as its module is (``train_meta``, ``baselines.tune``), with
``-`` for ``_`` also accepted (``train-meta``, and ``tune-baselines`` for ``baselines.tune``).
``sb3-avt --help`` lists every entry point, numbered and grouped as the README's sections are.
"""

from __future__ import annotations

import runpy
import sys

#: The README's sections, in its order (the stages' numbers are its ``## Stage N`` headings).
SECTIONS = (
    "stage 1: meta policies by self-play",
    "stage 2: the visual tracker by DAgger",
    "baselines and the w/o teacher-student ablation",
    "evaluation",
    "reports",
    "runs and the demo",
)

#: stage name (its module under ``sb3_avt``) -> (README section, one line on what it does)
STAGES: dict[str, tuple[str, str]] = {
    "train_meta": (SECTIONS[0], "meta policies by alternating self-play"),
    "finetune_tracker": (SECTIONS[0], "fine-tune the meta tracker (the teacher) against the pool"),
    "evaluate_meta": (SECTIONS[0], "the meta policies' tables and curriculum"),
    "distill": (SECTIONS[1], "the visual student by DAgger from the meta tracker"),
    "train_baseline": (
        SECTIONS[2],
        "end-to-end visual RL baselines (SARL, AD-VAT, ...), w/o teacher-student",
    ),
    "baselines.tune": (SECTIONS[2], "the two-stage baselines' box-controller gains"),
    "evaluate": (SECTIONS[3], "one tracker in chosen settings"),
    "evaluate_tracker": (SECTIONS[3], "a visual tracker's rows of the paper's tables"),
    "evaluate_baselines": (SECTIONS[3], "the two-stage baselines' rows"),
    "adversarial_test": (SECTIONS[3], "adversarial testing of trackers"),
    "seeing": (SECTIONS[3], "a student's attention beside the true target: fails at seeing or at steering?"),
    "report": (SECTIONS[4], "regenerate results/README.md from the result files"),
    "compare": (SECTIONS[4], "two results files: each difference and its standard error"),
    "curves": (SECTIONS[4], "tensorboard scalars of run folders as a picture"),
    "jobs": (SECTIONS[5], "stage runs from a jobs file, in order or as Ray tasks"),
    "demo": (SECTIONS[5], "a first-person video of the shipped student"),
}

#: other spellings of a stage's name (besides ``-`` for ``_``)
ALIASES = {"tune_baselines": "baselines.tune"}


def module(name: str) -> str:
    """The module ``sb3-avt name`` runs, e.g. ``sb3_avt.train_meta`` for ``train-meta``.

    Raises:
        ValueError: ``name`` is no stage; the message lists the valid ones.
    """
    key = name.replace("-", "_")
    key = ALIASES.get(key, key)
    if key not in STAGES:
        raise ValueError(f"unknown stage {name!r}; valid: {', '.join(STAGES)} (or with - for _)")
    return f"sb3_avt.{key}"


def usage() -> str:
    """``sb3-avt --help``: every stage under its README section, with the module it runs."""
    width = max(map(len, STAGES))
    lines = [
        "usage: sb3-avt STAGE [ARGS ...]   (sb3-avt STAGE --help for a stage's options)",
        "STAGE is the module's name, with - or _ (train_meta, train-meta): python -m sb3_avt.STAGE ARGS",
    ]
    for section in SECTIONS:
        lines += ["", f"{section}:"]
        lines += [f"  {name:<{width}}  {what}" for name, (where, what) in STAGES.items() if where == section]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Run the stage named by the first argument as ``python -m`` would, with the rest."""
    args = sys.argv[1:] if argv is None else list(argv)
    if not args or args[0] in ("-h", "--help"):
        print(usage())
        raise SystemExit(0 if args else 2)
    name, rest = args[0], args[1:]
    try:
        target = module(name)
    except ValueError as e:
        print(f"sb3-avt: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    sys.argv = [f"sb3-avt {name}", *rest]
    runpy.run_module(target, run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    main()
