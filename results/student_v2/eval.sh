#!/usr/bin/env bash
# The second cpu-preset student's rows on held-out seeds (9,000,000 + episode): two processes
# writing different folders. Usage: results/student/eval.sh STEP "METHOD LABEL" OUTDIR
set -u
cd "$(dirname "$0")/../.."; source .venv/bin/activate
STEP=$1; M=$2; OUT=$3; mkdir -p runs/logs
common=(--zoo zoo/meta --tracker student --step "$STEP" --method "$M" --seed 9000000 --no-progress)
/usr/bin/time -v python -m sb3_avt.evaluate_tracker "${common[@]}" --out "$OUT" --tables ablation simple_room \
  --columns simple_room:nav-4 simple_room:meta-2 simple_room:nav-0 simple_room:nav-2 > runs/logs/eval2_a.log 2>&1 &
a=$!
/usr/bin/time -v python -m sb3_avt.evaluate_tracker "${common[@]}" --out "$OUT/part2" --tables transfer simple_room \
  --columns urban:nav-4 parking:nav-2 simple_room:nav-1 simple_room:nav-3 > runs/logs/eval2_b.log 2>&1
wait $a
echo done > runs/logs/eval2.done
