# Issue 38: the perception student and its ablations, every one distilled from the same teacher
# (zoo/meta's meta tracker, step 7M) at the same budget (the `perception` preset: 104K DAgger steps,
# 84 px, the training room with wide looks, 3 random obstacles and augmentation in the loss), then
# their rows on held-out seeds (9,000,000 and up, 100 episodes a column) with
# experiments/student_perception/evaluate.sh's columns.
#
#   python -m sb3_avt.jobs experiments/issue38_perception.yaml --skip perception perception_rows no_perception no_perception_rows
#   python -m sb3_avt.jobs experiments/issue38_perception.yaml --resume         # after an interruption
#
# Session 24 ran the first four jobs (two training runs side by side on the 2 cores, about 80 min
# each; results/student_perception/README.md); the others are the next session's. A no-attention
# student cannot have the perception loss (it reads the ConvLSTM's state), so that ablation drops
# both, as the paper's ablation drops the attention. On one 2-core machine run two training jobs
# at a time at most (each is a sampler process and a one-thread learner).
jobs:
  - name: perception
    stage: distill
    args: [--preset, perception, --set, out_zoo=zoo/student_perception, --no-progress]
    retry_args: [--resume]
    cpus: 1
  - name: perception_rows
    stage: evaluate_tracker
    args: [--zoo, zoo/student_perception, --tracker, student, --opponents, zoo/meta,
           --budget, "perception preset: 104K of the paper's 2M DAgger steps", --seed, "9000000",
           --tables, simple_room, ablation, transfer,
           --columns, simple_room:nav-0, simple_room:nav-4, simple_room:meta-2, urban:nav-4, parking:nav-2,
           --out, results/student_perception, --no-progress]
    after: [perception]
  - name: no_perception
    stage: distill
    args: [--preset, perception, --set, learner.perception_weight=0,
           --set, run_dir=runs/distill_perception_noperc, --set, out_zoo=zoo/ablations_perception, --no-progress]
    retry_args: [--resume]
    cpus: 1
  - name: no_perception_rows
    stage: evaluate_tracker
    args: [--zoo, zoo/ablations_perception, --tracker, student, --opponents, zoo/meta,
           --method, "Ours w/o the perception loss (perception preset: 104K of the paper's 2M DAgger steps)",
           --seed, "9000000", --tables, simple_room, ablation, transfer,
           --columns, simple_room:nav-0, simple_room:nav-4, simple_room:meta-2, urban:nav-4, parking:nav-2,
           --out, results/ablations_perception, --no-progress]
    after: [no_perception]
  - name: no_attention
    stage: distill
    args: [--preset, perception, --set, student.attention=false, --set, learner.perception_weight=0,
           --set, run_dir=runs/distill_perception_no_attention, --set, out_zoo=zoo/ablations_perception,
           --no-progress]
    retry_args: [--resume]
    cpus: 1
  - name: no_attention_rows
    stage: evaluate_tracker
    args: [--zoo, zoo/ablations_perception, --tracker, student, --ablation, no_attention, --opponents, zoo/meta,
           --budget, "perception preset: 104K of the paper's 2M DAgger steps", --seed, "9000000",
           --tables, ablation, transfer, --out, results/ablations_perception, --no-progress]
    after: [no_attention]
  - name: no_curriculum
    stage: distill
    args: [--preset, perception, --set, "game.scripted=[target, distractor]",
           --set, run_dir=runs/distill_perception_no_curriculum, --set, out_zoo=zoo/ablations_perception,
           --no-progress]
    retry_args: [--resume]
    cpus: 1
  - name: no_curriculum_rows
    stage: evaluate_tracker
    args: [--zoo, zoo/ablations_perception, --tracker, student, --ablation, no_curriculum, --opponents, zoo/meta,
           --budget, "perception preset: 104K of the paper's 2M DAgger steps", --seed, "9000000",
           --tables, ablation, transfer, --out, results/ablations_perception, --no-progress]
    after: [no_curriculum]
