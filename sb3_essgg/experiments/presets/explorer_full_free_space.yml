# explorer_full (200-step cap) with the free-space channels, as the explorer_full benchmark.
# Report: results/explorer/.
description: explorer_full with the free-space channels, 3 seeds, learning curve, test-d4
agents: [explorer_full_free_space]
arms:
  explorer_full_free_space: {base: explorer_full, set: {free_space: true}}
seeds: [0, 1, 2]
save_freq: 50000
eval:
  splits: [train, test, test-d4]
  curve_episodes: 100
