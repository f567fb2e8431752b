#!/usr/bin/env bash
# Issue 38: the held-out evaluation of a perception-preset student (seeds 9,000,000 and up, 100
# episodes a setting): the plain room's Nav-0, Nav-4 and Meta-2, Urban City Nav-4 and Parking Lot
# Nav-2 (evaluate_tracker, the paper's columns), and the augmented room's Nav-4 (evaluate --augment).
# Meta-2 teams come from zoo/meta. GNU time writes <out>/<name>.time beside each file; BACKEND=ray
# runs the columns as Ray tasks (default: local, one after another in this process).
#   bash experiments/student_perception/evaluate.sh ZOO OUT [BUDGET_LABEL [METHOD]]
set -euo pipefail
zoo=${1:?the student pool, e.g. zoo/student_perception}
out=${2:?the results folder, e.g. results/student_perception}
budget=${3:-}  # the budget label, e.g. "perception preset: 104K DAgger steps" ("" : none)
method=${4:-}
py=${PYTHON:-python}
mkdir -p "$out"
extra=()
[[ -n "$method" ]] && extra+=(--method "$method")
[[ -n "$budget" ]] && extra+=(--budget "$budget")
/usr/bin/time -o "$out/columns.time" "$py" -m sb3_avt.evaluate_tracker --zoo "$zoo" --tracker student \
  --opponents zoo/meta --tables simple_room ablation transfer "${extra[@]}" \
  --columns simple_room:nav-0 simple_room:nav-4 simple_room:meta-2 urban:nav-4 parking:nav-2 \
  --episodes "${EPISODES:-100}" --seed 9000000 --backend "${BACKEND:-local}" --out "$out" --no-progress
/usr/bin/time -o "$out/augmented.time" "$py" -m sb3_avt.evaluate --zoo "$zoo" --pool-tracker student \
  --scene simple_room --augment --settings nav-4 --episodes "${EPISODES:-100}" --seed 9000000 --threads 1 \
  --no-progress --out "$out/augmented_room.json" ${method:+--method "$method"}
