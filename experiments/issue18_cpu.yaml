# The paper's comparisons at the `cpu` student's compute (issue 18), most informative first: each
# training job is the shipped `cpu` recipe with one thing changed, or a visual RL baseline given the
# student run's wall clock and CPU time (visual_rl_cpu.yaml: wall_seconds 4644, cpu_seconds 8309;
# it stops once both are spent), then its rows on held-out seeds (9,000,000 and up, 100 episodes a
# column) in the tables the paper lists it in.
#
#   python -m sb3_avt.jobs experiments/issue18_cpu.yaml                  # about 14 hours on 2 cores
#   python -m sb3_avt.jobs experiments/issue18_cpu.yaml --resume         # after an interruption
#   python -m sb3_avt.jobs experiments/issue18_cpu.yaml --backend ray --ray-address HEAD:6379
#
# A training job rerun (--resume) continues its run from the last checkpoint (retry_args); an
# evaluation job rerun skips the columns its files already hold. On one 2-core machine run them one
# after another (the local backend): a visual RL run beside other work still gets its CPU time, but
# takes that much longer. On a cluster, give each node one training job (cpus: 2).
jobs:
  - name: no_teacher
    stage: train_baseline
    args: [--method, no_teacher, --preset, cpu, --no-progress]
    retry_args: [--resume]
    cpus: 2
  - name: no_teacher_rows
    stage: evaluate_tracker
    args: [--zoo, zoo/baselines_cpu/no_teacher, --tracker, latest, --opponents, zoo/meta,
           --budget, "cpu budget (77 min)", --seed, "9000000",
           --out, results/ablations_cpu, --no-progress]
    after: [no_teacher]
  - name: no_attention
    stage: distill
    args: [--preset, cpu, --set, student.attention=false, --set, run_dir=runs/distill_cpu_no_attention,
           --set, out_zoo=zoo/ablations_cpu, --no-progress]
    retry_args: [--resume]
    cpus: 2
  - name: no_attention_rows
    stage: evaluate_tracker
    args: [--zoo, zoo/ablations_cpu, --tracker, student, --ablation, no_attention, --opponents, zoo/meta,
           --budget, "cpu preset (52K of 2M DAgger steps)", --seed, "9000000",
           --out, results/ablations_cpu, --no-progress]
    after: [no_attention]
  - name: sarl_plus
    stage: train_baseline
    args: [--method, sarl+, --preset, cpu, --no-progress]
    retry_args: [--resume]
    cpus: 2
  - name: sarl_plus_rows
    stage: evaluate_tracker
    args: [--zoo, zoo/baselines_cpu/sarl_plus, --tracker, latest, --opponents, zoo/meta,
           --budget, "cpu budget (77 min, 8,309 CPU-s)", --seed, "9000000", --out, results/baselines_cpu,
           --no-progress]
    after: [sarl_plus]
  - name: advat_plus
    stage: train_baseline
    args: [--method, advat+, --preset, cpu, --no-progress]
    retry_args: [--resume]
    cpus: 2
  - name: advat_plus_rows
    stage: evaluate_tracker
    args: [--zoo, zoo/baselines_cpu/advat_plus, --tracker, latest, --opponents, zoo/meta,
           --budget, "cpu budget (77 min, 8,309 CPU-s)", --seed, "9000000", --out, results/baselines_cpu,
           --no-progress]
    after: [advat_plus]
  - name: no_curriculum
    stage: distill
    args: [--preset, cpu, --set, "game.scripted=[target, distractor]",
           --set, run_dir=runs/distill_cpu_no_curriculum, --set, out_zoo=zoo/ablations_cpu, --no-progress]
    retry_args: [--resume]
    cpus: 2
  - name: no_curriculum_rows
    stage: evaluate_tracker
    args: [--zoo, zoo/ablations_cpu, --tracker, student, --ablation, no_curriculum, --opponents, zoo/meta,
           --budget, "cpu preset (52K of 2M DAgger steps)", --seed, "9000000",
           --out, results/ablations_cpu, --no-progress]
    after: [no_curriculum]
  - name: sarl
    stage: train_baseline
    args: [--method, sarl, --preset, cpu, --no-progress]
    retry_args: [--resume]
    cpus: 2
  - name: sarl_rows
    stage: evaluate_tracker
    args: [--zoo, zoo/baselines_cpu/sarl, --tracker, latest, --opponents, zoo/meta,
           --budget, "cpu budget (77 min, 8,309 CPU-s)", --seed, "9000000", --out, results/baselines_cpu,
           --no-progress]
    after: [sarl]
  - name: advat
    stage: train_baseline
    args: [--method, advat, --preset, cpu, --no-progress]
    retry_args: [--resume]
    cpus: 2
  - name: advat_rows
    stage: evaluate_tracker
    args: [--zoo, zoo/baselines_cpu/advat, --tracker, latest, --opponents, zoo/meta,
           --budget, "cpu budget (77 min, 8,309 CPU-s)", --seed, "9000000", --out, results/baselines_cpu,
           --no-progress]
    after: [advat]
