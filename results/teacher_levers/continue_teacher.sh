#!/usr/bin/env bash
# Issue 14, session 21: fine-tune zoo/meta's step-6M meta tracker (the paper preset's) for 1M more
# interactions with one setting changed, then measure it on held-out seeds (7,000,000 and up, 100
# episodes a setting, sampled actions): `evaluate` in Nav-0 and Nav-4 (contact rule) and the rays
# table of results/meta (`evaluate_meta`, Nav-0..4 and Meta-2).
#   bash results/teacher_levers/continue_teacher.sh lr1e4_1m --set finetune.learning_rate=0.0001
# The pool is a copy of zoo/meta without its student and its later meta trackers (the pool the
# session-21 runs used; the run starts from step 6M).
# Output: runs/lever_<name>/ (the run, finetune.time, the evaluation files).
set -eu
cd "$(dirname "$0")/../.."; source .venv/bin/activate
NAME=$1; shift
RUN=runs/lever_$NAME
mkdir -p "$RUN"
python results/teacher_levers/lever_pool.py "$RUN/pool" --meta-until 6000000
/usr/bin/time -v -o "$RUN/finetune.time" python -m sb3_avt.finetune_tracker --preset paper \
  --set zoo="$RUN/pool" --set run_dir="$RUN/run" --no-progress --set finetune.start_step=6000000 \
  --set finetune.interactions=1000000 "$@" > "$RUN/finetune.log" 2>&1
bash results/teacher_levers/eval_nav.sh "$RUN/eval_contact" contact --zoo "$RUN/pool" --pool-tracker meta
python -m sb3_avt.evaluate_meta --zoo "$RUN/pool" --out "$RUN/table" --parts table --episodes 100 \
  --seed 7000000 --threads 1 --no-progress > "$RUN/table.log" 2>&1
echo "done $NAME"
