# Benchmark, strict setting (once_per_position in training and evaluation: re-looking from a
# visited cell adds nothing), the selected agent explorer_strict: rho 0.003, 3 seeds x 400k env
# steps, stochastic policy, 100 eval episodes, curve every 50k. Chosen on the train kitchens over
# explorer_strict_rho005 (train 0.963 vs 0.958). Report: results/explorer/strict_rho003/.
description: explorer under once_per_position, rho 0.003, 3 seeds x 400k steps, 100 eval episodes
agents: [explorer_strict]
seeds: [0, 1, 2]
timesteps: 400000
visibility_update: [once_per_position]
vision: none
save_freq: 50000
overrides: {}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test]
  deterministic: false
  train_window: 200
  curve_episodes: 100
