# Benchmark, full coverage: a 200-step cap in training and evaluation, the agent still chooses
# Stop; rho 0.001 so that stopping pays only when (almost) nothing is left to find. The oracle's
# mean steps on the same starts is the yardstick. 3 seeds x 200k env steps, every_step, the
# stochastic policy (chosen beforehand: a deterministic policy caught in a loop would run to the
# cap). Report: results/explorer/full/.
description: explorer, 200-step cap, rho 0.001, 3 seeds x 200k steps, 100 eval episodes
agents: [explorer_full]
seeds: [0, 1, 2]
timesteps: 200000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {}  # the registry entry explorer_full has the 200-step cap
eval:
  episodes: 100
  max_steps: 200
  splits: [train, test, test-d4]  # test-d4: the 24 symmetric test layouts, evaluation only
  deterministic: false
  train_window: 200
  curve_episodes: 100
