#!/usr/bin/env bash
# One lever's tracker (or the shipped one: NAME=shipped reads zoo/meta) in the room with 4 random
# obstacles (EnvConfig.random_obstacles, issue 12's layout gap): Nav-0 and Nav-4, held-out seeds
# 7,000,000 and up, 50 episodes a setting, sampled actions, contact rule; rows into levers.json.
#   bash results/teacher_levers/obstacle_eval.sh control
set -eu
cd "$(dirname "$0")/../.."; source .venv/bin/activate
NAME=$1
RUN=runs/lever_$NAME; POOL=$RUN/pool
[ "$NAME" = shipped ] && POOL=zoo/meta && mkdir -p "$RUN"
python -m sb3_avt.evaluate --zoo "$POOL" --pool-tracker meta --settings nav-0 nav-4 --episodes 50 \
  --seed 7000000 --random-obstacles 4 --no-progress --out "$RUN/eval_obstacles.json" > "$RUN/eval_obstacles.log" 2>&1
python results/teacher_levers/summarise_levers.py "$NAME" "$RUN" ""
