# Distillation at the SPEC's budget (section 5): 2M env steps, 4 samplers running the student
# (beta 0: the student's sampled action is executed), 2 distractors from the pool every episode in
# the augmented room, buffer of the last 500 episodes, batches of 8 windows of 25 steps (truncated
# BPTT), Adam lr 1e-4, loss KL(teacher || student). Ratio bounds (not in the paper): 0.005..0.02
# updates per collected step, i.e. each collected step is trained on 1 to 4 times (8 x 25 = 200
# steps per update). A GPU learner (device auto) is assumed; the samplers run on the CPUs.
seed: 0
zoo: zoo/meta
out_zoo: null  # the pool the student goes to (null: zoo); e.g. zoo/ablations_cpu for an ablation
teacher_step: null
init_student: null  # a student's pool step in zoo to start from (parameters only)
run_dir: runs/distill
total_steps: 2000000
checkpoint_every: 50000
eval_every: 100000
eval_setting: nav-2
eval_episodes: 20
log_every: 20
threads: 1
wandb: offline
game:
  scene: simple_room
  num_distractors: 2
  image_size: 120
  augment: true
  augment_looks: scene  # with augment: the room's own textures; wide: random-palette families (see EnvConfig)
  random_obstacles: 0  # boxes of random size and place added to the room every episode (EnvConfig)
  max_steps: 500
  renderer: auto
  scripted: []  # [target, distractor]: the "w/o multi-agent curriculum" ablation
student:
  attention: true
  lstm_hidden_size: 256
sampler:
  num_samplers: 4
  games_per_sampler: 1
  navigator_games: 0  # games (the last ones) of the scripted Nav-x walkers instead of pool teams
  navigator_from: 0  # collected steps before the navigator games join (a curriculum)
  strategy: uniform
  device: cpu
  publish_every: 20
  queue_size: 8
  threads: 1
  beta: {kind: constant, start: 0.0}
  backend: local  # local: sampler processes here; ray: Ray actors (pip install 'sb3_avt[ray]')
  ray_address: null  # a Ray cluster to join (null: RAY_ADDRESS, else a local instance)
learner:
  learning_rate: 0.0001
  batch_size: 8
  window: 25
  buffer_episodes: 500
  learning_starts: 8
  min_updates_per_step: 0.005
  max_updates_per_step: 0.02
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
