# Issue 12, transfer: the shipped `cpu` student (version 3, zoo/meta step 2552178) goes on learning in
# the augmented training room (random floor, wall and player textures and light every episode).
# Why: on tuning seeds (8,000,000 and up, 20 episodes) the shipped student loses the target even
# with no distractor at all outside the plain room: SR 0.00 in Urban City Nav-0, 0.00 in Parking Lot
# Nav-0 and 0.10 in the augmented training room's Nav-0. It learned the plain room's look, not the
# target's. Version 4 met the augmented room only with look-alikes and with the student driving
# soon after, and won 0 of 34 of its own games there.
# What differs from the `cpu` preset:
# - init_student: the version-3 student's parameters (a fresh Adam and an empty buffer);
# - 30K steps: Nav-0 augmented with the teacher driving to 12K, then 1-3 look-alikes augmented
#   (one game in four on pool teams), beta falling from 1 to 0.5 between 16K and 26K (the student
#   drives half of the steps at the end), and the last 4K steps in the plain room.
# 52K (version 3) + 30K steps stay inside issue 12's 2.5 hours of this machine.
#   python -m sb3_avt.distill --preset experiments/issue12_augmented_continuation.yaml
seed: 0
zoo: zoo/meta
out_zoo: runs/distill_cpu_augmented_pool  # measured here before it may join zoo/meta
teacher_step: null
init_student: 2552178  # the shipped version-3 student
run_dir: runs/distill_cpu_augmented
total_steps: 30000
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
  augment: false  # see above; the curriculum's phases keep it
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
  beta: {kind: linear, start: 1.0, end: 0.5, steps: 10000, hold: 16000}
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
  - {start: 0, navigator_games: 4, num_distractors: 0, augment: true}  # Nav-0, augmented
  - {start: 12000, navigator_games: 3, num_distractors: [1, 3], augment: true}  # + look-alikes
  - {start: 26000, navigator_games: 3, num_distractors: [1, 3], augment: false}  # back in the plain room
