# Adversarial testing in seconds, for the demo and the tests: short episodes, two games, small rollouts.
interactions: 2000
seeds: [0, 1]
phase_interactions: 500
order: [target, distractor]
num_distractors: 2
num_games: 2
scene: simple_room
max_steps: 100
eval_every: 500
eval_episodes: 2
normalize_reward: true
target: {learning_rate: 0.001, n_steps: 32, batch_size: 64, n_epochs: 2, gamma: 0.95, gae_lambda: 0.95, clip_range: 0.2, ent_coef: 0.03, vf_coef: 0.5, max_grad_norm: 0.5}
distractor: {learning_rate: 0.001, n_steps: 16, batch_size: 64, n_epochs: 2, gamma: 0.95, gae_lambda: 0.95, clip_range: 0.2, ent_coef: 0.03, vf_coef: 0.5, max_grad_norm: 0.5}
threads: 1
