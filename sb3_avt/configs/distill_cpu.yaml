# Distillation on a 2-core CPU machine in well under 2.5 hours: a lighter student, a learner set up
# for a CPU, and a curriculum that starts where learning is easiest. What differs from the paper
# preset, and why (issue 12; results/student/README.md has the measurements):
# - student: ConvLSTM 32 channels with a 3x3 kernel (paper: 128, 5x5); the rest of the topology is
#   the paper's. 2.2M parameters instead of 5.3M, and the ConvLSTM no longer dominates the cost.
# - learner: Adam lr 1e-3 with eps 1e-8 (SB3's 1e-5 caps the ConvLSTM's steps at about 1 % of the
#   learning rate: its gradient elements are about 1e-7); batches of 32 windows of 8 steps; the
#   buffer's stored window-start states recomputed by the current student every 250 updates.
# - ratio: 0.05 updates per collected step (each step is trained on about 13 times; min = max, so
#   there is no post-collection tail); the learner sets the pace and one sampler process with four
#   games is throttled to it. The learner has two torch threads: the sampler waits for it most of the
#   time (teacher-driven games collect about 80 steps/s against the 10-20 the learner needs), and a
#   32 x 8 update takes 1.3-1.6 s of wall clock with two threads against 2.4-2.5 s with one
#   (BENCHMARKS.md). Every process flushes denormal floats to zero (sb3_avt.common.torch_setup):
#   without it an update took 6-10x longer.
# - curriculum (the `curriculum` phases): first the scripted navigator's target alone (Nav-0, four
#   games), where the student learns where the target is in the image; then 1-3 look-alikes, then
#   2-4, in three of the four games, the fourth replaying the pool's target-distractor teams.
#   Earlier recipes, measured: pool teams first (12K steps) then Nav-2 gave Nav-0 SR 0.22; the
#   navigator's games with 0-4 distractors from the start stayed on the plateau of the teacher's
#   action frequencies for 1,045 updates; behaviour cloning on Nav-0 alone left it (issue 12).
# - plain room (game.augment false): the Nav-x and Meta-x settings are measured in the plain room,
#   and issue 12's pilot that tracked (Nav-0 SR 1.00) was behaviour-cloned there; this curriculum
#   was not tried in the augmented room, which the paper relies on for transfer to the unseen scenes
#   (the paper preset keeps it).
# - behaviour cloning first: the teacher drives for the first 22K steps (beta 1, no student forward
#   pass in the samplers), then beta falls linearly to 0 over 14K steps and the student drives
#   (DAgger) to the end.
seed: 0
zoo: zoo/meta
out_zoo: null  # the pool the student goes to (null: zoo); e.g. zoo/ablations_cpu for an ablation
teacher_step: null
init_student: null  # a student's pool step in zoo to start from (parameters only)
run_dir: runs/distill_cpu
total_steps: 52000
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
  augment_looks: scene  # with augment: the room's own textures; wide: random-palette families (see EnvConfig)
  random_obstacles: 0  # boxes of random size and place added to the room every episode (EnvConfig)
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
  beta: {kind: linear, start: 1.0, end: 0.0, steps: 14000, hold: 22000}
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
  labels: false  # store every frame's label map (training data only; issue 38)
  perception_weight: 0.0  # 0: the paper's student (the KL alone)
  perception_dice: 0.0
  color_jitter: 0.0  # augmentation of the student's images in its loss only (0: off)
  random_conv_prob: 0.0
  paste_prob: 0.0
curriculum:
  - {start: 0, navigator_games: 4, num_distractors: 0}  # Nav-0 in every game
  - {start: 10000, navigator_games: 3, num_distractors: [1, 3]}  # + look-alikes; one pool game
  - {start: 22000, navigator_games: 3, num_distractors: [2, 4]}
