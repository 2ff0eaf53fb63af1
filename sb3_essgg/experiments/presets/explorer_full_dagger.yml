# Benchmark, full coverage with and without DAgger, on the same episodes: explorer_full (200-step
# cap, rho 0.001, PPO on the map) and explorer_full_dagger (the same, its first 40k env steps
# DAgger with the oracle expert in 4 rounds, then PPO with a cloning term decaying over 100k
# steps). Everything else as the explorer_full benchmark: 3 seeds x 200k env steps (DAgger's
# included), stochastic actions, checkpoints every 50k for the learning curve, 100 episodes per
# seed and split, and the 24 symmetric test layouts (test-d4). Report:
# results/explorer/full_dagger/ ("Agents against each other" is the DAgger ablation).
description: full coverage, explorer_full vs explorer_full_dagger, 3 seeds x 200k steps
agents: [explorer_full, explorer_full_dagger]
seeds: [0, 1, 2]
timesteps: 200000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {}  # both registry entries have the 200-step cap
eval:
  episodes: 100
  max_steps: 200
  splits: [train, test, test-d4]  # test-d4: the 24 symmetric test layouts, evaluation only
  deterministic: false
  train_window: 200
  curve_episodes: 100
