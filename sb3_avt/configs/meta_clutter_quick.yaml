# Issue 39: the quick preset with the clutter of meta_clutter_paper.yaml (random obstacles drawn per
# episode, wide looks, occupancy grid and target memory): the pilot that shows it trains end to end.
seed: 0
zoo: zoo/meta_clutter_quick
run_dir: runs/meta_clutter_quick
pool_mode: own  # own: refuse a pool holding other runs' entries; append: share it (see README)
game:
  scene: simple_room
  num_distractors: [0, 2]
  max_steps: 500
  augment: true  # textures and light drawn per episode ...
  augment_looks: wide  # ... from the wide families (obstacles too)
  collision: contact  # contact: any contact is penalised; players: only other players (issue 14)
  player_contact_penalty: -1.0  # what a step touching another player costs (-1: the SPEC; a training switch, issue 14)
  range_readings: 0  # range readings of walls and obstacles in the tracker's state (0: none; issue 14)
  tracker_motion: true  # its own velocity and blocked flag, from the first self-play step
  random_obstacles: [0, 6]  # 0 to 6 boxes of random size and place, the count drawn per episode
  occupancy_grid: 12  # 12x12 cells over 6 m around the tracker, in its frame
  target_memory: true  # where and how long ago the tracker last saw the target
selfplay:
  total_interactions: 120000
  phase_interactions: 30000
  order: [tracker, target, tracker, distractor]
  snapshot_every: 30000
  num_games: 8
  strategy: mostly_latest
  normalize_reward: true
  backend: local  # ray: the games on ray_actors Ray actors, num_games each (fine-tuning: split over them; pip install 'sb3_avt[ray]')
  ray_actors: 2
  ray_address: null  # a Ray cluster to join (null: RAY_ADDRESS, else a local instance)
tracker: {learning_rate: 0.001, n_steps: 128, batch_size: 128, n_epochs: 4, gamma: 0.95, ent_coef: 0.01}
target: {learning_rate: 0.001, n_steps: 128, batch_size: 128, n_epochs: 4, gamma: 0.95, ent_coef: 0.03}
distractor: {learning_rate: 0.001, n_steps: 64, batch_size: 256, n_epochs: 4, gamma: 0.95, ent_coef: 0.03}
finetune:
  interactions: 40000
  learning_rate: 0.0005
  strategy: uniform
  gamma: null  # null keeps the tracker's own discount
  gae_lambda: null  # null keeps the tracker's own (0.95)
  ent_coef: null  # null keeps the tracker's own entropy bonus
  num_games: 8
  navigator_games: 0  # games whose target and distractors are the scripted Nav-x walkers
  num_distractors: null  # the fine-tuning games' distractor range (null: the game's)
  player_contact_penalty: null  # a fine-tuning step touching another player (null: the game's)
  tracker_motion: null  # the tracker reads its motion in the fine-tuning only (null: the game's)
  start_step: null  # the pool tracker to fine-tune (null: the latest self-play snapshot)
  keep_every: null  # also keep the tracker every this many interactions in run_dir/finetune/curve (null: only the final one)
  polish: {interactions: 0, learning_rate: 0.0001, ent_coef: 0.0}  # a second fine-tuning of the result, in run_dir/polish (0: none)
threads: 1
wandb: offline
