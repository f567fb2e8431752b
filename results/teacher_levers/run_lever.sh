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
if [ ! -d "$RUN/pool" ]; then
  cp -r zoo/meta "$RUN/pool.tmp"
  python - "$RUN/pool.tmp" <<'PY'
import sys
from sb3_avt.pool.zoo import Zoo
zoo = Zoo.open(sys.argv[1])
for e in zoo.entries("tracker"):
    if e.metrics.get("meta_tracker") or e.metrics.get("student"):
        zoo.remove("tracker", e.step, run=e.run)
print("fine-tuning starts from tracker step", zoo.latest("tracker").step)
PY
  mv "$RUN/pool.tmp" "$RUN/pool"
fi
/usr/bin/time -v -o "$OUT/$NAME.time" python -m sb3_avt.finetune_tracker --preset paper \
  --set zoo="$RUN/pool" --set run_dir="$RUN/run" --no-progress "$@" > "$RUN/finetune.log" 2>&1
for RULE in contact players; do
  python -m sb3_avt.evaluate --zoo "$RUN/pool" --pool-tracker meta --settings nav-0 nav-4 \
    --episodes 100 --seed 7000000 --collision "$RULE" --no-progress --out "$RUN/eval_$RULE.json" \
    > "$RUN/eval_$RULE.log" 2>&1
done
python results/teacher_levers/summarise_levers.py "$NAME" "$RUN" "$*"
echo "lever $NAME done"
