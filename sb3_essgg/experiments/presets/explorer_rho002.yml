# Thesis setting, a candidate not selected: as the explorer_thesis preset with rho 0.002 per
# step (lower on train: 0.959 vs 0.963). Report: results/explorer/thesis_rho002/.
description: explorer (PPO + map, rho 0.002), 3 seeds x 400k steps, deterministic, 100 eval episodes
agents: [explorer_rho002]
seeds: [0, 1, 2]
timesteps: 400000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test]
  deterministic: true
  train_window: 200
  curve_episodes: 100
