# Meta stage at the SPEC's budget: 2M interactions of alternating self-play (the tracker trains in
# every other 100K phase), then 0.5M of fine-tuning the tracker against the whole pool (lr 5e-4).
# Snapshots every 50K interactions. PPO: lr 1e-3 as the SPEC's A3C; minibatches of 128 so that each
# rollout gives 32 gradient steps (with 512, 8 steps per rollout, the tracker did not learn in 60K).
seed: 0
zoo: zoo/meta
run_dir: runs/meta
game:
  scene: simple_room
  num_distractors: [0, 4]
  max_steps: 500
selfplay:
  total_interactions: 2000000
  phase_interactions: 100000
  order: [tracker, target, tracker, distractor]
  snapshot_every: 50000
  num_games: 8
  strategy: mostly_latest
  normalize_reward: true
tracker: {learning_rate: 0.001, n_steps: 128, batch_size: 128, n_epochs: 4, gamma: 0.95, ent_coef: 0.01}
target: {learning_rate: 0.001, n_steps: 128, batch_size: 128, n_epochs: 4, gamma: 0.95, ent_coef: 0.03}
distractor: {learning_rate: 0.001, n_steps: 64, batch_size: 256, n_epochs: 4, gamma: 0.95, ent_coef: 0.03}
finetune:
  interactions: 500000
  learning_rate: 0.0005
  strategy: uniform
  gamma: null  # null keeps the tracker's own discount
  ent_coef: null  # null keeps the tracker's own entropy bonus
  num_games: 8
threads: 1
wandb: offline
