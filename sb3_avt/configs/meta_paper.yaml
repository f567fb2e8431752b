# Meta stage at the SPEC's budget: 2M interactions of alternating self-play, then 0.5M of
# fine-tuning the tracker against the whole pool (lr 5e-4). Snapshots every 50K interactions.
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
  order: [tracker, target, distractor]
  snapshot_every: 50000
  num_games: 8
  strategy: mostly_latest
  normalize_reward: true
tracker: {learning_rate: 0.0003, n_steps: 128, batch_size: 512, n_epochs: 4, gamma: 0.95, ent_coef: 0.01}
target: {learning_rate: 0.0003, n_steps: 128, batch_size: 512, n_epochs: 4, gamma: 0.95, ent_coef: 0.03}
distractor: {learning_rate: 0.0003, n_steps: 64, batch_size: 1024, n_epochs: 4, gamma: 0.95, ent_coef: 0.03}
finetune:
  interactions: 500000
  learning_rate: 0.0005
  strategy: uniform
  num_games: 8
threads: 1
wandb: offline
