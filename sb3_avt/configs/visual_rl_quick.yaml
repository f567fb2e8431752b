# Visual RL baselines in about a minute on a CPU, for smoke runs: a few hundred tracker interactions
# on the smallest image the network takes (115; the paper: 120), two games, short rollouts. It runs
# every part of a method (--set method=sarl+, advat, advat+, no_teacher); it trains nothing useful.
method: sarl
seed: 0
interactions: 384
wall_seconds: null       # a wall-clock budget in seconds as well (the cpu preset: the student run's)
cpu_seconds: null        # and a CPU-time budget (with both, the run stops once both are spent)
num_games: 2
image_size: 115
augment: true
scene: simple_room
max_steps: 200
num_distractors: 2
renderer: auto
attention: null          # null: off for SARL / AD-VAT (as in the paper), on for no_teacher
network: {lstm_hidden_size: 256, conv_lstm_channels: 128, conv_lstm_kernel: 5, attention_channels: 16, feature_channels: 16}
phase_interactions: 128
target_phase_interactions: 128
checkpoint_every: 128
normalize_reward: true
zoo: zoo/meta            # no_teacher: target-distractor teams drawn from this pool
strategy: uniform
pools_root: zoo/baselines_quick
runs_root: runs/baselines_quick
device: auto
tracker: {learning_rate: 0.001, n_steps: 32, batch_size: 32, n_epochs: 2, gamma: 0.9, ent_coef: 0.01}
target: {learning_rate: 0.001, n_steps: 32, batch_size: 32, n_epochs: 2, gamma: 0.9, ent_coef: 0.03}
threads: 1
wandb: offline
