# Distillation on a 2-core CPU machine in well under 2.5 hours: a lighter student, a learner set up
# for a CPU, and a curriculum that adds the scripted navigator's games once the student has learned
# where the target is. What differs from the paper preset, and why (issue 12):
# - student: ConvLSTM 32 channels with a 3x3 kernel (paper: 128, 5x5); the rest of the topology is
#   the paper's. 2.2M parameters instead of 5.3M, and the ConvLSTM no longer dominates the cost.
# - learner: Adam lr 1e-3 with eps 1e-8 (SB3's 1e-5 caps the ConvLSTM's steps at about 1 % of the
#   learning rate: its gradient elements are about 1e-7); batches of 32 windows of 8 steps; the
#   buffer's stored window-start states recomputed by the current student every 250 updates.
# - behaviour cloning first: the teacher drives for the first 16K steps (beta 1, no student forward
#   pass in the samplers), then beta falls linearly to 0 over 16K steps and the student drives
#   (DAgger) to the end.
# - games: the pool's target-distractor teams (the replayed multi-agent curriculum, 2 distractors,
#   augmented room) in all four games of the sampler until 12K steps; from then on three of the
#   four play the scripted navigator's target and look-alikes (Nav-2) instead. Measured
#   (results/student/README.md): on pool teams alone the student leaves the plateau of the
#   teacher's action frequencies after about 300 updates (10K steps), and tracks pool teams but not
#   the navigator's target (Nav-0..4 SR 0.01-0.03); with navigator games from the start (3 of 4,
#   0-4 distractors) it was still on that plateau after 1,045 updates (35K steps).
# - ratio: 0.03 updates per collected step (min = max, so there is no post-collection tail); the
#   learner (one core, about 2 s an update) sets the pace and one sampler process with four games
#   (the other core) is throttled to it. Every process flushes denormal floats to zero
#   (sb3_avt.common.torch_setup): without it an update took 6-10x longer after about 100 updates.
seed: 0
zoo: zoo/meta
teacher_step: null
run_dir: runs/distill_cpu
total_steps: 48000
checkpoint_every: 5000
eval_every: 0
eval_setting: nav-2
eval_episodes: 20
log_every: 10
threads: 1
wandb: offline
game:
  scene: simple_room
  num_distractors: 2
  image_size: 120
  augment: true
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
  navigator_from: 12000  # ... from 12K collected steps on; before, pool teams in all four
  strategy: uniform
  device: cpu
  publish_every: 20
  queue_size: 4
  threads: 1
  beta: {kind: linear, start: 1.0, end: 0.0, steps: 16000, hold: 16000}
  backend: local  # local: sampler processes here; ray: Ray actors (pip install 'sb3_avt[ray]')
  ray_address: null  # a Ray cluster to join (null: RAY_ADDRESS, else a local instance)
learner:
  learning_rate: 0.001
  adam_eps: 1.0e-8
  batch_size: 32
  window: 8
  buffer_episodes: 80
  learning_starts: 8
  min_updates_per_step: 0.03
  max_updates_per_step: 0.03
  flip_prob: 0.5
  flip_burn_in: 0
  max_grad_norm: 10.0
  device: cpu
  compress_level: 1
  refresh_every: 250
