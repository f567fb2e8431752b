# Adversarial testing at the paper's budget (SPEC section 6): the tracker frozen, the target and two
# distractors (the Meta-2 setting) start from the pool's latest meta policies and learn for 100K
# interactions, alternating 10K phases (5 target, 5 distractor), 3 seeds. PPO settings are those of
# the meta presets (lr 1e-3, gamma 0.95, entropy 0.03). The curve: 16 evaluation episodes before
# learning and after every 10K interactions (11 points).
interactions: 100000
seeds: [0, 1, 2]
phase_interactions: 10000
order: [target, distractor]
num_distractors: 2
num_games: 8
scene: simple_room
max_steps: 500
eval_every: 10000
eval_episodes: 16
normalize_reward: true
target: {learning_rate: 0.001, n_steps: 128, batch_size: 128, n_epochs: 4, gamma: 0.95, gae_lambda: 0.95, clip_range: 0.2, ent_coef: 0.03, vf_coef: 0.5, max_grad_norm: 0.5}
distractor: {learning_rate: 0.001, n_steps: 64, batch_size: 256, n_epochs: 4, gamma: 0.95, gae_lambda: 0.95, clip_range: 0.2, ent_coef: 0.03, vf_coef: 0.5, max_grad_norm: 0.5}
threads: 1
