# The shipped methods (sb3_avt/reporting/shipped.py reads this; the report's first section shows
# their rows only, each with its budget; every other row is in its history section).
# One entry per shipped method: role (student, teacher, ablation, baseline, reference), files
# (glob patterns under results/, each file the rows of one method), budget (what it was trained
# at; shown wherever its rows appear), readme (its study folder's report). Adding a shipped
# baseline is one entry.
format_version: 1
methods:
  - role: student
    files: [student/ours_cpu_preset_*.json]
    budget: "cpu preset: 52K of the paper's 2M DAgger steps, 2,609 updates"
    readme: student/README.md
  - role: teacher
    files: [meta/meta_tracker.json, transfer/meta_*.json]
    budget: "paper preset, step 7M: 2M self-play + 4M + 1M fine-tuning"
    readme: meta/README.md
  - role: ablation
    files: [ablations_cpu/no_curriculum_*.json]
    budget: "cpu preset: 52K of the paper's 2M DAgger steps"
    readme: ablations_cpu/README.md
  - role: ablation
    files: [ablations_cpu/no_teacher_student_*.json]
    budget: "cpu budget: 77 min, 87K RL interactions"
    readme: ablations_cpu/README.md
  - role: ablation
    files: [ablations_cpu/no_attention_*.json]
    budget: "cpu preset: 52K of the paper's 2M DAgger steps"
    readme: ablations_cpu/README.md
  - role: baseline
    files: [baselines_cpu/sarl_cpu_*.json]
    budget: "cpu budget: 77 min, 8,309 CPU-s, 204K interactions"
    readme: baselines_cpu/README.md
  - role: baseline
    files: [baselines_cpu/sarl_plus_cpu_*.json]
    budget: "cpu budget: 77 min, 8,309 CPU-s, 167K interactions"
    readme: baselines_cpu/README.md
  - role: baseline
    files: [baselines_cpu/advat_cpu_*.json]
    budget: "cpu budget: 77 min, 8,309 CPU-s, 157K interactions"
    readme: baselines_cpu/README.md
  - role: baseline
    files: [baselines_cpu/advat_plus_cpu_*.json]
    budget: "cpu budget: 77 min, 8,309 CPU-s, 137K interactions"
    readme: baselines_cpu/README.md
  - role: baseline
    files: [baselines/csrt_*.json]
    budget: "no training: OpenCV tracker + tuned box controller"
    readme: baselines/README.md
  - role: baseline
    files: [baselines/kcf_*.json]
    budget: "no training: OpenCV tracker + tuned box controller"
    readme: baselines/README.md
  - role: baseline
    files: [baselines/mil_*.json]
    budget: "no training: OpenCV tracker + tuned box controller"
    readme: baselines/README.md
  - role: baseline
    files: [baselines/nanotrack_follow_*.json]
    budget: "no training: NanoTrack v2 (GOT-10k weights) + follow controller tuned on Nav-0"
    readme: baselines/README.md
  - role: reference
    files: [baselines/oracle_follow_*.json]
    budget: "privileged: the true box from the renderer + the same follow controller"
    readme: baselines/README.md
  - role: reference
    files: [follower/nav.json, transfer/follower_*.json]
    budget: "hand-written, no training"
    readme: follower/README.md
  - role: reference
    files: [planner/planner_room.json, planner/planner_urban.json, planner/planner_parking.json]
    budget: "hand-written, no training (held-out seeds 9M+)"
    readme: planner/README.md
