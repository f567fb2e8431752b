#!/usr/bin/env bash
# Issue 39: the privileged planner's rows beside the plain follower's, held-out seeds 9,000,000 and
# up, 100 episodes a setting. One process at a time, one thread, niced; wall and CPU seconds of each
# run go to results/planner/<tracker>_<name>.time (GNU time: elapsed, user + system).
#   bash experiments/planner/measure.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=results/planner
PY=${PY:-.venv/bin/python}
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
run() {  # tracker name args...
  local tracker=$1 name=$2; shift 2
  /usr/bin/time -f "%e s wall, %U s user, %S s system" -o "$OUT/${tracker}_${name}.time" \
    nice -n 10 "$PY" -m sb3_avt.evaluate --tracker "$tracker" --episodes 100 --seed 9000000 \
    --no-progress --out "$OUT/${tracker}_${name}.json" "$@" > "$OUT/${tracker}_${name}.log" 2>&1
}
for tracker in planner follower; do
  run "$tracker" room --settings nav-0 nav-4
  run "$tracker" obstacles4 --settings nav-0 nav-4 --random-obstacles 4
  run "$tracker" urban --scene urban --settings nav-4
  run "$tracker" parking --scene parking --settings nav-2
done
