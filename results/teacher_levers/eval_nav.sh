#!/usr/bin/env bash
# The levers' measurement (issue 14): Nav-0 and Nav-4 on held-out seeds 7,000,000 and up, 100
# episodes a setting, sampled actions, under one collision rule; OUT.json and OUT.log.
#   bash results/teacher_levers/eval_nav.sh OUT RULE TRACKER_ARGS...
#   bash results/teacher_levers/eval_nav.sh runs/lever_x/eval_contact contact --zoo runs/lever_x/pool --pool-tracker meta
# Called by run_lever.sh, continue_teacher.sh and eval_curve.sh from the repository root.
set -eu
OUT=$1; RULE=$2; shift 2
python -m sb3_avt.evaluate "$@" --settings nav-0 nav-4 --episodes 100 --seed 7000000 \
  --collision "$RULE" --no-progress --out "$OUT.json" > "$OUT.log" 2>&1
