# Issue 14, thesis setting, second choice of rho: as the `explorer` preset (PPO + map, 400k env
# steps, 3 seeds, deterministic actions, 100 eval episodes, learning curve every 50k) but with
# rho 0.002 per step. The `explorer` preset (rho 0.003) uses ~20 of the 25 mean steps the target
# allows; the rho 0.01 -> 0.005 -> 0.003 selection runs rose on train with every step down. Which
# of the two is "the" agent is decided on the train kitchens only (results/explorer/README.md).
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
