seed: 0
zoo: zoo/meta
out_zoo: runs/distill_t7m_ablations_pool
teacher_step: null
init_student: null
run_dir: runs/distill_cpu_t7m_no_attention
total_steps: 52000
checkpoint_every: 5000
eval_every: 0
eval_setting: nav-2
eval_episodes: 20
log_every: 10
threads: 2
wandb: offline
game:
  scene: simple_room
  num_distractors: 2
  image_size: 120
  augment: false
  augment_looks: scene
  random_obstacles: 0
  max_steps: 500
  renderer: auto
  scripted: []
student:
  lstm_hidden_size: 256
  conv_lstm_channels: 32
  conv_lstm_kernel: 3
  attention_channels: 16
  feature_channels: 16
  attention: false
sampler:
  num_samplers: 1
  games_per_sampler: 4
  navigator_games: 3
  navigator_from: 0
  strategy: uniform
  device: cpu
  publish_every: 20
  queue_size: 4
  threads: 1
  beta:
    kind: linear
    start: 1.0
    end: 0.0
    steps: 14000
    decay: 0.5
    hold: 22000
  backend: local
  ray_address: null
learner:
  learning_rate: 0.001
  adam_eps: 1.0e-08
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
- start: 0
  navigator_games: 4
  num_distractors: 0
  augment: null
  random_obstacles: null
- start: 10000
  navigator_games: 3
  num_distractors:
  - 1
  - 3
  augment: null
  random_obstacles: null
- start: 22000
  navigator_games: 3
  num_distractors:
  - 2
  - 4
  augment: null
  random_obstacles: null
