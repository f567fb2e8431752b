# Issue 12, transfer, third try (run in session 15; no transfer: results/student_obstacles/): the shipped `cpu` student (version 3, zoo/meta step
# 2552178) goes on learning in the training room with the wide looks *and* random obstacles
# (game.augment_looks: wide; the phases set random_obstacles: 4 boxes of random size, place and wall
# texture every episode).
# Why: in the unseen scenes the student loses the target even alone (Nav-0 SR 0.00), most often once
# the target walks behind an obstacle or building (results/student_wide/: with the room's player looks
# on the scenes' players it still finds the target only 0.10-0.20 of the time), and the training room
# has no obstacles. The wide looks alone (experiments/issue12_wide_continuation.yaml) did not transfer
# and cost the plain room, most where the student drove in wide-augmented games it could not yet play.
# What differs from the wide continuation:
# - random obstacles in every augmented phase (the teacher, which does not see them, still labels
#   every step: it loses the target behind them 15-25 % of the time, results/notes.md);
# - beta never reaches 0: the teacher drives the first 8K steps, then beta falls to 0.3 by 20K and stays,
#   so the student is never alone in a room it has not learned;
# - the plain room's Nav-2..4 games of version 3 alternate with the augmented phases and come last.
#   python -m sb3_avt.distill --preset experiments/issue12_obstacle_continuation.yaml
seed: 0
zoo: zoo/meta
out_zoo: runs/distill_cpu_obstacles_pool  # measured here before it may join zoo/meta
teacher_step: null
init_student: 2552178  # the shipped version-3 student
run_dir: runs/distill_cpu_obstacles
total_steps: 32000
checkpoint_every: 5000
eval_every: 0
eval_setting: nav-2
eval_episodes: 20
log_every: 10
threads: 2  # the learner's torch threads (see above)
wandb: offline
game:
  scene: simple_room
  num_distractors: 2
  image_size: 120
  augment: false  # the curriculum's phases set it
  augment_looks: wide
  random_obstacles: 0  # the curriculum's phases set it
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
  beta: {kind: linear, start: 1.0, end: 0.3, steps: 12000, hold: 8000}
  backend: local  # local: sampler processes here; ray: Ray actors (pip install 'sb3_avt[ray]')
  ray_address: null  # a Ray cluster to join (null: RAY_ADDRESS, else a local instance)
learner:
  learning_rate: 0.001
  adam_eps: 1.0e-8
  batch_size: 32
  window: 8
  buffer_episodes: 80
  learning_starts: 8
  min_updates_per_step: 0.05
  max_updates_per_step: 0.05
  flip_prob: 0.5
  flip_burn_in: 0
  max_grad_norm: 10.0
  device: cpu
  compress_level: 1
  refresh_every: 250
curriculum:
  - {start: 0, navigator_games: 4, num_distractors: 0, augment: true, random_obstacles: 4}  # Nav-0, the teacher drives
  - {start: 8000, navigator_games: 3, num_distractors: [2, 4], augment: false, random_obstacles: 0}  # version 3's last games
  - {start: 12000, navigator_games: 3, num_distractors: [0, 2], augment: true, random_obstacles: 4}
  - {start: 18000, navigator_games: 3, num_distractors: [2, 4], augment: false, random_obstacles: 0}
  - {start: 22000, navigator_games: 3, num_distractors: [1, 3], augment: true, random_obstacles: 4}
  - {start: 28000, navigator_games: 3, num_distractors: [2, 4], augment: false, random_obstacles: 0}  # plain room last
