#!/usr/bin/env bash
# v4 student: transfer columns first, then the rest (held-out seeds 9,000,000 + episode)
set -eu
cd "$(dirname "$0")/../.."; source .venv/bin/activate; mkdir -p runs/logs
STEP=$1; M=$2; OUT=$3; shift 3
/usr/bin/time -v python -m sb3_avt.evaluate_tracker --zoo zoo/meta --tracker student --step "$STEP" \
  --method "$M" --seed 9000000 --no-progress --out "$OUT" --tables simple_room ablation transfer \
  --backend ray "$@" > runs/logs/eval_v4.log 2>&1
echo done
