# Strict setting, the candidate not selected (registry explorer_strict_rho005): as the
# explorer_strict preset with rho 0.005 and 3 seeds x 300k env steps. Report:
# results/explorer/strict/.
description: explorer under once_per_position, 3 seeds x 300k steps, 100 eval episodes
agents: [explorer_strict_rho005]
seeds: [0, 1, 2]
timesteps: 300000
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
