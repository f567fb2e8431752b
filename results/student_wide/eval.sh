#!/usr/bin/env bash
# The wide-looks continuation's rows in all eight columns on held-out seeds (9,000,000 + episode),
# every column a Ray task (two at a time on a 2-core machine); the student is measured in zoo/meta.
# Usage: results/student_wide/eval.sh STEP "METHOD LABEL" OUTDIR
set -eu
cd "$(dirname "$0")/../.."; source .venv/bin/activate; mkdir -p runs/logs
STEP=$1; M=$2; OUT=$3
/usr/bin/time -v python -m sb3_avt.evaluate_tracker --zoo zoo/meta --tracker student --step "$STEP" \
  --method "$M" --seed 9000000 --no-progress --out "$OUT" --tables simple_room ablation transfer \
  --backend ray > runs/logs/eval_student_wide.log 2>&1
echo done >> runs/logs/eval_student_wide.log
