#!/usr/bin/env bash
# Issue 40's rows, one process at a time, most important first (as run: logs in runs/).
# NanoTrack's weights: --nanotrack-weights DIR, $SB3_AVT_NANOTRACK, or ../shared/third_party/nanotrack.
set -u
cd "$(dirname "$0")/../.."
E="nice -n 5 .venv/bin/python -m sb3_avt.evaluate_baselines --controller follow --episodes 100 --seed 9000000 --out results/baselines"
run() { echo "=== $(date -u +%T) $*" >> runs/eval_all.log; $E "$@" > "runs/eval_$(echo "$*" | tr ' ' '_' | tr -d '-').log" 2>&1; echo "=== $(date -u +%T) done rc=$?" >> runs/eval_all.log; }
mkdir -p runs
run --tracker nanotrack --suite nav --settings nav-0 nav-4
run --tracker nanotrack --suite transfer
run --tracker oracle --suite nav --settings nav-0 nav-4
run --tracker oracle --suite transfer
run --tracker nanotrack --suite nav --settings nav-1 nav-2 nav-3
run --tracker oracle --suite nav --settings nav-1 nav-2 nav-3
echo ALLDONE >> runs/eval_all.log
# Then the adversarial test of NanoTrack at the paper preset (3 seeds x 100K interactions), each seed
# written to the results file as it finishes:
nice -n 5 .venv/bin/python -m sb3_avt.adversarial_test --tracker nanotrack --zoo zoo/meta \
  --out results/adversarial_nanotrack > runs/adv_nanotrack.log 2>&1
