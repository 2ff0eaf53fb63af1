# Issue 14, strict setting: as the explorer preset, but trained and evaluated under
# visibility_update=once_per_position (re-looking from a cell already visited adds nothing: the
# spin loophole closed), with rho 0.005 (hyperparams/explorer_strict_rho005.py) and the stochastic policy
# (single seed F: train 0.938 stochastic vs 0.937 deterministic, a tie; test not looked at).
# 3 seeds x 300k env steps.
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
