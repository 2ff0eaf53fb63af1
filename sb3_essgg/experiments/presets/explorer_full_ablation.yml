# Benchmark, full coverage: explorer_full (200-step cap, rho 0.001, PPO on a +-4 m map) and one
# change at a time, on the same episodes: explorer_full_dagger (its first 40k env steps DAgger
# with the oracle expert in 4 rounds, then PPO with a cloning term decaying over 100k steps) and
# explorer_full_r24 (a +-6 m map, radius 24 cells). Everything else as the explorer_full
# benchmark: 3 seeds x 200k env steps (DAgger's included), stochastic actions, checkpoints every
# 50k for the learning curve, 100 episodes per seed and split, and the 24 symmetric test layouts
# (test-d4). Report: results/explorer/full_ablation/ ("Agents against each other").
description: full coverage, explorer_full vs DAgger vs a larger map, 3 seeds x 200k steps
agents: [explorer_full, explorer_full_dagger, explorer_full_r24]
seeds: [0, 1, 2]
timesteps: 200000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {}  # every registry entry here has the 200-step cap
eval:
  episodes: 100
  max_steps: 200
  splits: [train, test, test-d4]  # test-d4: the 24 symmetric test layouts, evaluation only
  deterministic: false
  train_window: 200
  curve_episodes: 100
