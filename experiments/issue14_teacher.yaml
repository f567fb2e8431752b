# Every table that depends on the shipped meta tracker (issue 14), measured again for a new teacher
# in zoo/meta, on held-out seeds (7,000,000 and up; training and the levers' tuning used none of the
# curriculum's or transfer's episodes), sampled actions, 100 episodes a setting as the SPEC's tables.
#
#   python -m sb3_avt.jobs experiments/issue14_teacher.yaml --backend ray   # about 50 min on 2 cores
#   python -m sb3_avt.jobs experiments/issue14_teacher.yaml --resume        # after an interruption
#
# Outputs land in runs/teacher/ and are copied into results/ by hand with the prose that reads them
# (results/meta, results/visibility, results/transfer, results/adversarial). The two curriculum jobs
# merge into one curriculum.json, so the second comes after the first.
jobs:
  - name: table
    stage: evaluate_meta
    args: [--zoo, zoo/meta, --out, runs/teacher/meta, --parts, table, --episodes, "100",
           --seed, "7000000", --threads, "1", --no-progress]
  - name: table_cone
    stage: evaluate_meta
    args: [--zoo, zoo/meta, --out, runs/teacher/cone, --parts, table, --episodes, "100",
           --seed, "7000000", --visibility, cone, --threads, "1", --no-progress]
  - name: curriculum_follower
    stage: evaluate_meta
    args: [--zoo, zoo/meta, --out, runs/teacher/meta, --parts, curriculum, --curriculum-trackers, follower,
           --curriculum-episodes, "50", --curriculum-points, "9", --seed, "7000000", --threads, "1", --no-progress]
  - name: curriculum_meta
    stage: evaluate_meta
    args: [--zoo, zoo/meta, --out, runs/teacher/meta, --parts, curriculum, --curriculum-trackers, meta,
           --curriculum-episodes, "50", --curriculum-points, "9", --seed, "7000000", --threads, "1", --no-progress]
    after: [curriculum_follower]
  - name: report
    stage: evaluate_meta
    args: [--zoo, zoo/meta, --out, runs/teacher/meta, --parts, report, --no-progress]
    after: [table, curriculum_meta]
  - name: urban
    stage: evaluate
    args: [--zoo, zoo/meta, --scene, urban, --settings, nav-4, --episodes, "100", --seed, "7000000",
           --out, runs/teacher/transfer/meta_urban.json, --no-progress]
  - name: parking
    stage: evaluate
    args: [--zoo, zoo/meta, --scene, parking, --settings, nav-2, --episodes, "100", --seed, "7000000",
           --out, runs/teacher/transfer/meta_parking.json, --no-progress]
  - name: adversarial
    stage: adversarial_test
    args: [--tracker, meta, --zoo, zoo/meta, --out, runs/teacher/adversarial, --no-progress]
