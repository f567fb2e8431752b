# Issue 38's recipe, NOT YET RUN: the `cpu` preset plus the free labels, the dense perception loss
# and randomisation the student can learn (results/student_perception/README.md has the command).
# What differs from distill_cpu.yaml, and why:
# - learner.labels: every training frame's per-pixel class map (background, static, target,
#   distractor) from the same render (benchmarks/bench_labels.py: BENCHMARKS.md).
# - learner.perception_weight 1.0 (+ dice 0.5): a target map and a distractor map read from the
#   ConvLSTM attention state, BCE + soft Dice against the labels, beside the KL; the student's own
#   parameters are the paper's network (the head lives in the learner).
# - image side 84: the CNN map is 6 x 6 (120 px: 10 x 10; 64 px: 3 x 3, where a target and a
#   look-alike share a cell more often than not), and a learner step costs about 0.35x the 120 px
#   one (issue 38's measurement), so the updates per step go up 2.4x (0.05 -> 0.12) for about the
#   learner time of the cpu run per collected step.
# - the training room randomised from the first step: wide looks, 3 random obstacles, and in the
#   learner colour jitter, random convolutions and background textures pasted through the labels
#   (the student's images only; the teacher labels the grounded state). Urban City and Parking
#   Lot are never trained or tuned on.
# - 104K steps (twice the cpu preset's) for about 10.4K updates: the 2.5-hour budget is to be
#   checked by the run itself (the pilot in the study README is 15 CPU-minutes, not a result).
seed: 0
zoo: zoo/meta
out_zoo: null  # the pool the student goes to (null: zoo); e.g. zoo/ablations_cpu for an ablation
teacher_step: null
init_student: null  # a student's pool step in zoo to start from (parameters only)
run_dir: runs/distill_perception
total_steps: 104000
checkpoint_every: 10000
eval_every: 0
eval_setting: nav-2
eval_episodes: 20
log_every: 10
threads: 1  # one learner thread: two beside the sampler cost 2.2-2.6x the CPU a step (issue 38), as the measured run (results/student_perception) had
wandb: offline
game:
  scene: simple_room
  num_distractors: 2
  image_size: 84
  augment: true  # the training room's random light and looks, every phase
  augment_looks: wide  # random-palette families of every pattern (EnvConfig)
  random_obstacles: 3  # boxes of random size and place added to the room every episode
  max_steps: 500
  renderer: auto
  scripted: []  # [target, distractor]: the "w/o multi-agent curriculum" ablation
student:
  attention: true
  lstm_hidden_size: 256
  conv_lstm_channels: 32
  conv_lstm_kernel: 3
  attention_channels: 16
  feature_channels: 16
sampler:
  num_samplers: 1
  games_per_sampler: 4
  navigator_games: 3  # the last three of the four games: Nav-x walkers; the first: pool teams
  navigator_from: 0  # (the phases below set the navigator games)
  strategy: uniform
  device: cpu
  publish_every: 20
  queue_size: 4
  threads: 1
  beta: {kind: linear, start: 1.0, end: 0.0, steps: 28000, hold: 44000}
  backend: local  # local: sampler processes here; ray: Ray actors (pip install 'sb3_avt[ray]')
  ray_address: null  # a Ray cluster to join (null: RAY_ADDRESS, else a local instance)
learner:
  learning_rate: 0.001
  adam_eps: 1.0e-8
  batch_size: 32
  window: 8
  buffer_episodes: 80
  learning_starts: 8
  min_updates_per_step: 0.12
  max_updates_per_step: 0.12
  flip_prob: 0.5
  flip_burn_in: 0
  max_grad_norm: 10.0
  device: cpu
  compress_level: 1
  refresh_every: 250
  labels: true  # store every frame's label map (training data only)
  perception_weight: 1.0
  perception_dice: 0.5
  color_jitter: 0.3  # the student's images only
  random_conv_prob: 0.25
  paste_prob: 0.5
curriculum:
  - {start: 0, navigator_games: 4, num_distractors: 0}  # Nav-0 in every game
  - {start: 20000, navigator_games: 3, num_distractors: [1, 3]}  # + look-alikes; one pool game
  - {start: 44000, navigator_games: 3, num_distractors: [2, 4]}
