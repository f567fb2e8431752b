# Meta stage at the SPEC's budget: 2M interactions of alternating self-play (the tracker trains in
# every other 100K phase), then 0.5M of fine-tuning the tracker against the whole pool (lr 5e-4).
# Snapshots every 50K interactions. PPO: lr 1e-3 as the SPEC's A3C; minibatches of 128 so that each
# rollout gives 32 gradient steps (with 512, 8 steps per rollout, the tracker did not learn in 60K).
seed: 0
zoo: zoo/meta
run_dir: runs/meta
pool_mode: own  # own: refuse a pool holding other runs' entries; append: share it (see README)
game:
  scene: simple_room
  num_distractors: [0, 4]
  max_steps: 500
  augment: false  # textures and light drawn per episode (issue 12)
  augment_looks: scene  # with augment: the room's own textures (scene) or the wide families (wide)
  collision: contact  # contact: any contact is penalised; players: only other players (issue 14)
  player_contact_penalty: -1.0  # what a step touching another player costs (-1: the SPEC; a training switch, issue 14)
  range_readings: 0  # range readings of walls and obstacles in the tracker's state (0: none; issue 14)
  tracker_motion: false  # the tracker's own velocity and blocked flag in its state (issue 14)
  random_obstacles: 0  # boxes of random size and place added to the room every episode, or [low, high] drawn per episode (issues 12, 39)
  occupancy_grid: 0  # cells a side of the tracker's egocentric 6 m occupancy grid of walls and obstacles (0: none; issue 39)
  target_memory: false  # where and how long ago the tracker last saw the target (issue 39)
selfplay:
  total_interactions: 2000000
  phase_interactions: 100000
  order: [tracker, target, tracker, distractor]
  snapshot_every: 50000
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
  # Issue 14: 4M interactions (the SPEC's fine-tuning is 0.5M), 6 of the 8 games on the scripted Nav-x
  # walkers, 2-4 distractors in every fine-tuning game, and the tracker reading its own motion (its
  # smoothed velocity and whether its last move was blocked) in the fine-tuning only, so that the
  # teacher follows closely as well as it survives. Measured from the 2M self-play snapshot of
  # zoo/meta (held-out seeds 7M+, 100 episodes a setting, results/teacher_levers): the SPEC's recipe
  # Nav-0 AR 228, Nav-4 258; 2M of this recipe without the motion 380 / 309 (SR 1.00 / 0.92); all of
  # it (4M, motion) 395 / 348 (SR 0.99 / 0.91), about 108 min of one core with the other busy.
  # The SPEC's fine-tuning: --set finetune.interactions=500000 --set finetune.navigator_games=0
  # --set finetune.num_distractors=null --set finetune.tracker_motion=null.
  interactions: 4000000
  learning_rate: 0.0005
  strategy: uniform
  # Fine-tuning discounts at 0.99 instead of the self-play 0.95: the episode ends after the target
  # has been out of view (occluded included) for 50 steps, and at 0.95 that end is 0.95**50 = 0.08 of
  # a step's weight away, too faint to learn to step around an occluder. Measured (100 episodes a
  # setting, same pool): SR Nav-0..4 0.97/0.93/0.87/0.80/0.78 -> 0.99/0.98/0.94/0.88/0.85, Meta-2
  # 0.73 -> 0.77, at a lower AR (the tracker keeps ~3.2 m instead of 2.5); 0.995 was worse.
  gamma: 0.99
  gae_lambda: null  # null keeps the tracker's own (0.95)
  ent_coef: null  # null keeps the tracker's own entropy bonus
  num_games: 8
  navigator_games: 6  # games whose target and distractors are the scripted Nav-x walkers
  num_distractors: [2, 4]  # the fine-tuning games' distractor range (null: the game's)
  player_contact_penalty: null  # a fine-tuning step touching another player (null: the game's)
  tracker_motion: true  # the tracker reads its motion in the fine-tuning only (null: the game's)
  start_step: null  # the pool tracker to fine-tune (null: the latest self-play snapshot)
  keep_every: null  # also keep the tracker every this many interactions in run_dir/finetune/curve (null: only the final one)
  # Then a second fine-tuning of that meta tracker, in run_dir/polish, with the same games and discount:
  # 1M more at lr 1e-4 without the entropy bonus (issue 14, session 21: zoo/meta's step-7M teacher).
  # Measured (held-out seeds 7M+, 100 episodes a setting, results/teacher_levers): Nav-0 AR 394.3 ->
  # 403.2, Nav-4 342.7 -> 349.8 (seeds 9M+); about 24 min of one core. None: interactions 0.
  polish: {interactions: 1000000, learning_rate: 0.0001, ent_coef: 0.0}
threads: 1
wandb: offline
