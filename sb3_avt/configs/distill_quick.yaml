# Distillation in minutes on a CPU, for the demo and smoke runs: one sampler process with two games,
# short episodes, small batches. It exercises the whole pipeline; it does not make a good student.
seed: 0
zoo: zoo/meta_quick
out_zoo: null  # the pool the student goes to (null: zoo); e.g. zoo/ablations_cpu for an ablation
teacher_step: null
init_student: null  # a student's pool step in zoo to start from (parameters only)
run_dir: runs/distill_quick
total_steps: 4000
checkpoint_every: 1000
eval_every: 0
eval_setting: nav-2
eval_episodes: 5
log_every: 5
threads: 1
wandb: offline
game:
  scene: simple_room
  num_distractors: 2
  image_size: 120
  augment: true
  augment_looks: scene  # with augment: the room's own textures; wide: random-palette families (see EnvConfig)
  random_obstacles: 0  # boxes of random size and place added to the room every episode (EnvConfig)
  max_steps: 200
  renderer: auto
  scripted: []  # [target, distractor]: the "w/o multi-agent curriculum" ablation
student:
  attention: true
  lstm_hidden_size: 256
sampler:
  num_samplers: 1
  games_per_sampler: 2
  navigator_games: 0  # games (the last ones) of the scripted Nav-x walkers instead of pool teams
  navigator_from: 0  # collected steps before the navigator games join (a curriculum)
  strategy: uniform
  device: cpu
  publish_every: 5
  queue_size: 8
  threads: 1
  beta: {kind: linear, start: 1.0, end: 0.0, steps: 2000}
  backend: local  # local: sampler processes here; ray: Ray actors (pip install 'sb3_avt[ray]')
  ray_address: null  # a Ray cluster to join (null: RAY_ADDRESS, else a local instance)
learner:
  learning_rate: 0.0001
  batch_size: 4
  window: 20
  buffer_episodes: 100
  learning_starts: 2
  min_updates_per_step: 0.002
  max_updates_per_step: 0.01
  flip_prob: 0.5
  flip_burn_in: 0
  max_grad_norm: 10.0
  device: auto
  compress_level: 1
  labels: false  # store every frame's label map (training data only; issue 38)
  perception_weight: 0.0  # 0: the paper's student (the KL alone)
  perception_dice: 0.0
  color_jitter: 0.0  # augmentation of the student's images in its loss only (0: off)
  random_conv_prob: 0.0
  paste_prob: 0.0
curriculum: []  # phases by collected steps that change the games, e.g. [{start: 0, navigator_games: 4, num_distractors: 0}, ...]
