# Issue 38, session 24: the perception loss on a student that already tracks. The 104K-step
# `perception` preset from scratch in the randomised room did not learn to track even in the plain
# room (results/student_perception: Nav-0 SR 0.25, 0.14 without the loss), so this starts from the
# shipped `cpu` student (version 3, zoo/meta step 2552178, 120 px, plain room) and goes on in the
# randomised training room with the free labels, the perception loss and the loss-side
# augmentation; `--set learner.perception_weight=0` is the same without the loss.
# What differs from issue12_augmented_continuation.yaml (which had neither labels nor loss):
# - the wide looks and 3 random obstacles in the first two phases; the last 4K steps plain;
# - labels, perception_weight 1.0 (+ dice 0.5), colour jitter, random convolutions, pasted textures;
# - 24K steps (1,200 updates): two runs side by side on the 2 cores in about 40 minutes.
#   python -m sb3_avt.distill --preset experiments/issue38_perception_continuation.yaml
seed: 0
zoo: zoo/meta
out_zoo: runs/distill_perc_cont_pool  # measured here before it may join zoo/meta
teacher_step: null
init_student: 2552178  # the shipped version-3 student
run_dir: runs/distill_perc_cont
total_steps: 24000
checkpoint_every: 5000
eval_every: 0
eval_setting: nav-2
eval_episodes: 20
log_every: 10
threads: 1  # one learner thread: two runs share the 2 cores
wandb: offline
game:
  scene: simple_room
  num_distractors: 2
  image_size: 120
  augment: false  # see above; the curriculum's phases keep it
  augment_looks: wide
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
  beta: {kind: linear, start: 1.0, end: 0.5, steps: 8000, hold: 10000}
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
  labels: true
  perception_weight: 1.0
  perception_dice: 0.5
  color_jitter: 0.3
  random_conv_prob: 0.25
  paste_prob: 0.5
curriculum:
  - {start: 0, navigator_games: 4, num_distractors: 0, augment: true, random_obstacles: 3}  # Nav-0, randomised
  - {start: 8000, navigator_games: 3, num_distractors: [1, 3], augment: true, random_obstacles: 3}  # + look-alikes
  - {start: 20000, navigator_games: 3, num_distractors: [1, 3], augment: false, random_obstacles: 0}  # the plain room
