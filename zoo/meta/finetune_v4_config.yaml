seed: 0
zoo: runs/lever_lr1e4_ent0_1m/pool
run_dir: runs/lever_lr1e4_ent0_1m/run
pool_mode: own
game:
  scene: simple_room
  num_distractors:
  - 0
  - 4
  max_steps: 500
  augment: false
  collision: contact
  player_contact_penalty: -1.0
  range_readings: 0
  tracker_motion: false
  random_obstacles: 0
selfplay:
  total_interactions: 2000000
  phase_interactions: 100000
  order:
  - tracker
  - target
  - tracker
  - distractor
  snapshot_every: 50000
  num_games: 8
  strategy: mostly_latest
  normalize_reward: true
  backend: local
  ray_actors: 2
  ray_address: null
tracker:
  learning_rate: 0.001
  n_steps: 128
  batch_size: 128
  n_epochs: 4
  gamma: 0.95
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
target:
  learning_rate: 0.001
  n_steps: 128
  batch_size: 128
  n_epochs: 4
  gamma: 0.95
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.03
  vf_coef: 0.5
  max_grad_norm: 0.5
distractor:
  learning_rate: 0.001
  n_steps: 64
  batch_size: 256
  n_epochs: 4
  gamma: 0.95
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.03
  vf_coef: 0.5
  max_grad_norm: 0.5
finetune:
  interactions: 1000000
  learning_rate: 0.0001
  strategy: uniform
  num_games: 8
  gamma: 0.99
  gae_lambda: null
  ent_coef: 0.0
  navigator_games: 6
  num_distractors:
  - 2
  - 4
  player_contact_penalty: null
  tracker_motion: true
  start_step: 6000000
  keep_every: null
threads: 1
wandb: offline
