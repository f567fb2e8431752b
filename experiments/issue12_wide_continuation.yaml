# Issue 12, transfer, second try: the shipped `cpu` student (version 3, zoo/meta step 2552178) goes on
# learning in the training room augmented with the *wide* looks (game.augment_looks: wide): 32 floors,
# 32 walls and 64 player textures of every pattern, each with a random palette, and 1 to 8 player looks
# an episode (all players alike now and then, as in Parking Lot). None is an unseen scene's texture.
# Why: the first continuation (experiments/issue12_augmented_continuation.yaml) learned the augmented
# room (Nav-0 SR 0.10 -> 0.75) and still scored 0.00 in Urban City and Parking Lot, whose players wear
# textures no room look resembles; and its 14K steps of augmented look-alikes in a row left the student
# misled in the plain room's Nav-4 (SR 0.57 -> 0.15).
# What differs from the first continuation:
# - the wide looks;
# - augmented and plain-room phases alternate (4-6K steps each; the buffer's 80 episodes span several
#   phases, so every batch mixes both), and the plain room's Nav-2..4 phase of version 3 comes last;
# - the teacher drives the first 6K steps (augmented Nav-0), then beta falls to 0 by 16K.
# 52K (version 3, 1 h 17 min) + 28K steps stay inside issue 12's 2.5 hours of this machine.
#   python -m sb3_avt.distill --preset experiments/issue12_wide_continuation.yaml
seed: 0
zoo: zoo/meta
out_zoo: runs/distill_cpu_wide_pool  # measured here before it may join zoo/meta
teacher_step: null
init_student: 2552178  # the shipped version-3 student
run_dir: runs/distill_cpu_wide
total_steps: 28000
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
  beta: {kind: linear, start: 1.0, end: 0.0, steps: 10000, hold: 6000}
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
  - {start: 0, navigator_games: 4, num_distractors: 0, augment: true}  # Nav-0, wide looks, the teacher drives
  - {start: 6000, navigator_games: 3, num_distractors: [2, 4], augment: false}  # version 3's last games
  - {start: 10000, navigator_games: 3, num_distractors: [1, 3], augment: true}
  - {start: 16000, navigator_games: 3, num_distractors: [2, 4], augment: false}
  - {start: 20000, navigator_games: 3, num_distractors: [1, 3], augment: true}
  - {start: 24000, navigator_games: 3, num_distractors: [2, 4], augment: false}  # plain room last
