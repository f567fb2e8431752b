# Visual RL baselines and the "w/o teacher-student" ablation at the compute of the distillation
# stage's `cpu` preset on this 2-core machine (issue 18): the same network as the student (ConvLSTM
# 32 channels, 3x3 kernel; the rest the paper's), the same 2 torch threads, and the student run's
# time as the budget: its wall clock (`wall_seconds`, 1 h 17 min 24 s) and its CPU time
# (`cpu_seconds`, 8,309 s; results/student/README.md). The run stops once it has used both, so
# alone on the machine it stops at about the student's wall clock, and beside other work it runs
# longer but still gets the student's CPU time (the interaction cap of 2M is not reached on a CPU).
# A run records the wall and CPU seconds it used in state.json and in its pool entry. The learner
# settings are the paper preset's (the SPEC's A3C settings in RecurrentPPO) with four games.
# Pick the method with --method (sarl, sarl+, advat, advat+, no_teacher).
method: sarl
seed: 0
interactions: 2000000
wall_seconds: 4644
cpu_seconds: 8309
num_games: 4
image_size: 120
augment: false           # the room the shipped student was trained in (its `cpu` preset: plain)
scene: simple_room
max_steps: 500
num_distractors: 2
renderer: auto
attention: null          # null: off for SARL / AD-VAT (as in the paper), on for no_teacher
network: {lstm_hidden_size: 256, conv_lstm_channels: 32, conv_lstm_kernel: 3, attention_channels: 16, feature_channels: 16}
phase_interactions: 10000
target_phase_interactions: 10000
checkpoint_every: 5000
normalize_reward: true
zoo: zoo/meta            # no_teacher: target-distractor teams drawn from this pool
strategy: uniform
pools_root: zoo/baselines_cpu
runs_root: runs/baselines_cpu
device: cpu
tracker: {learning_rate: 0.001, n_steps: 64, batch_size: 128, n_epochs: 4, gamma: 0.9, ent_coef: 0.01}
target: {learning_rate: 0.001, n_steps: 64, batch_size: 128, n_epochs: 4, gamma: 0.9, ent_coef: 0.03}
threads: 2
wandb: offline
