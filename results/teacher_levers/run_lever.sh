#!/usr/bin/env bash
# One lever of issue 14: fine-tune the 2M self-play tracker of zoo/meta again with one setting
# changed, then measure it in Nav-0 and Nav-4 on held-out seeds (7,000,000 and up, 100 episodes a
# setting, sampled actions) under both collision rules.
#   bash results/teacher_levers/run_lever.sh control                                  # today's recipe
#   bash results/teacher_levers/run_lever.sh players --set game.collision=players
# The pool is a copy of zoo/meta without its fine-tuned meta tracker and its student (the 2M
# self-play snapshots and the curriculum's target-distractor teams every 250K, as shipped), so every
# lever starts from the same snapshot against the same opponents. Output: runs/lever_<name>/ (the
# run and its evaluation files), results/teacher_levers/<name>.time (wall and CPU of the
# fine-tuning), and the lever's rows in results/teacher_levers/levers.json (summarise_levers.py;
# kept out of the paper's tables: these trackers are candidates, not the shipped teacher).
set -eu
cd "$(dirname "$0")/../.."; source .venv/bin/activate
NAME=$1; shift
RUN=runs/lever_$NAME; OUT=results/teacher_levers
mkdir -p "$RUN"
[ -d "$RUN/pool" ] || python results/teacher_levers/lever_pool.py "$RUN/pool"
/usr/bin/time -v -o "$OUT/$NAME.time" python -m sb3_avt.finetune_tracker --preset paper \
  --set zoo="$RUN/pool" --set run_dir="$RUN/run" --no-progress "$@" > "$RUN/finetune.log" 2>&1
for RULE in contact players; do
  bash results/teacher_levers/eval_nav.sh "$RUN/eval_$RULE" "$RULE" --zoo "$RUN/pool" --pool-tracker meta
done
python results/teacher_levers/summarise_levers.py "$NAME" "$RUN" "$*"
echo "lever $NAME done"
