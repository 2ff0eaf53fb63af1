# Issue 14, strict setting, second choice: as the explorer_strict preset (once_per_position in
# training and evaluation, the stochastic policy, 100 eval episodes, curve every 50k), but with
# rho 0.003 and 400k env steps, as the thesis-setting preset `explorer` (the strict curves were
# still rising on train: 0.962 / 0.955 / 0.958 at 300k vs 0.925 / 0.950 / 0.914 at 100k).
# Which of the two is "the" strict agent is decided on the train kitchens only.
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
