# rl-baselines3-zoo hyperparameters for PPO on sb3_avt's gymnasium ids (the tracker's view of a Nav-x
# game; the grounded state, a Dict, unless --env-kwargs says otherwise), one entry per id as rl_zoo3
# looks them up. From anywhere the package is installed:
#
#   python -m rl_zoo3.train --algo ppo --env sb3_avt/Nav-2-v0 --gym-packages sb3_avt --conf-file sb3_avt.configs.rl_zoo
#
# (sb3_avt.configs.rl_zoo is this file as rl_zoo3's python-package form; from a clone
# --conf-file sb3_avt/configs/rl_zoo_ppo.yaml reads it as a path.) Not tuned and no result measured
# with them: SB3's PPO defaults with the Dict policy, 4 games and rollouts of 512 steps (an episode
# lasts up to 500) and the entropy bonus (0.01) of the SPEC's A3C trackers. Read with yaml.safe_load only.
sb3_avt/Nav-0-v0: &ppo
  policy: MultiInputPolicy
  n_envs: 4
  n_timesteps: 1000000
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  ent_coef: 0.01
sb3_avt/Nav-1-v0: *ppo
sb3_avt/Nav-2-v0: *ppo
sb3_avt/Nav-3-v0: *ppo
sb3_avt/Nav-4-v0: *ppo
sb3_avt/Urban-Nav-0-v0: *ppo
sb3_avt/Urban-Nav-1-v0: *ppo
sb3_avt/Urban-Nav-2-v0: *ppo
sb3_avt/Urban-Nav-3-v0: *ppo
sb3_avt/Urban-Nav-4-v0: *ppo
sb3_avt/Parking-Nav-0-v0: *ppo
sb3_avt/Parking-Nav-1-v0: *ppo
sb3_avt/Parking-Nav-2-v0: *ppo
sb3_avt/Parking-Nav-3-v0: *ppo
sb3_avt/Parking-Nav-4-v0: *ppo
