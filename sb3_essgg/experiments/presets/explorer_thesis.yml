# Benchmark, thesis setting (every_step, 40-step cap, the agent chooses Stop): the selected
# explorer (registry explorer_thesis: SB3 PPO, egocentric memory map, map CNN, recall reward,
# rho 0.003) beside the random walk and the frontier explorer of its own mean length, random-40,
# spin-then-walk and the oracle. 3 seeds x 400k env steps, checkpoints every 50k evaluated for the
# learning curve, 100 evaluation episodes per seed and split. Chosen on the train kitchens only:
# rho 0.003 (3 seeds x 150k: train 0.947 vs 0.942 for rho 0.005 and 0.924 for 0.01) and
# deterministic actions (>= stochastic on train in three single-seed runs). Report:
# results/explorer/thesis/.
description: explorer (PPO + map, rho 0.003), 3 seeds x 400k steps, deterministic, 100 eval episodes
agents: [explorer_thesis]
seeds: [0, 1, 2]
timesteps: 400000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test, test-d4]  # test-d4: the 24 symmetric test layouts, evaluation only
  deterministic: true
  train_window: 200
  curve_episodes: 100
