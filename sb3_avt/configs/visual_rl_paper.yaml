# Visual RL baselines at the SPEC's budget: 2M tracker interactions on 120x120 images of the augmented
# training room, episodes of 500 steps. Tracker: the SPEC's A3C settings (lr 1e-3, gamma 0.9, entropy
# 0.01) in RecurrentPPO, 8 games x 64 steps per rollout, minibatches of 128, 4 epochs. AD-VAT's target
# (a meta policy on the grounded state): entropy 0.03 as the SPEC's target; tracker and target phases
# of 50K game steps each, so AD-VAT plays about 4M game steps for the tracker's 2M.
# Pick the method with --method (sarl, sarl+, advat, advat+, no_teacher).
method: sarl
seed: 0
interactions: 2000000
wall_seconds: null       # a wall-clock budget in seconds as well (the cpu preset: the student run's)
cpu_seconds: null        # and a CPU-time budget (with both, the run stops once both are spent)
num_games: 8
image_size: 120
augment: true
scene: simple_room
max_steps: 500
num_distractors: 2
renderer: auto
attention: null          # null: off for SARL / AD-VAT (as in the paper), on for no_teacher
network: {lstm_hidden_size: 256, conv_lstm_channels: 128, conv_lstm_kernel: 5, attention_channels: 16, feature_channels: 16}
phase_interactions: 50000
target_phase_interactions: 50000
checkpoint_every: 50000
normalize_reward: true
zoo: zoo/meta            # no_teacher: target-distractor teams drawn from this pool
strategy: uniform
pools_root: zoo/baselines
runs_root: runs/baselines
device: auto
tracker: {learning_rate: 0.001, n_steps: 64, batch_size: 128, n_epochs: 4, gamma: 0.9, ent_coef: 0.01}
target: {learning_rate: 0.001, n_steps: 64, batch_size: 128, n_epochs: 4, gamma: 0.9, ent_coef: 0.03}
threads: 1
wandb: offline
