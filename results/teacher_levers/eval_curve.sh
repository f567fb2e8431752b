#!/usr/bin/env bash
# Issue 14's learning curves: evaluate every kept fine-tuning checkpoint of a folder that has no
# evaluation yet, as the levers are (Nav-0 and Nav-4, 100 episodes a setting, held-out seeds
# 7,000,000 and up, sampled actions, the contact rule), one at a time on one core.
#   bash results/teacher_levers/eval_curve.sh runs/lever_motion_4m/curve
# A checkpoint is a tracker .zip (the `finetune.keep_every` curve's, or one copied from the run's
# checkpoint); its evaluation lands beside it as eval_<name>.json. curve.py tabulates them.
set -eu
cd "$(dirname "$0")/../.."; source .venv/bin/activate
DIR=$1
for ZIP in $(find "$DIR" -name 'tracker-*.zip' | sort); do
  OUT="$DIR/eval_$(basename "$ZIP" .zip).json"
  [ -e "$OUT" ] && continue
  bash results/teacher_levers/eval_nav.sh "${OUT%.json}" contact --model "$ZIP"
  echo "evaluated $ZIP"
done
