# Benchmark, full coverage (200-step cap): explorer_full, 3 seeds, its 200k steps.
# Report: results/explorer/full/.
description: explorer_full, 3 seeds, learning curve, test-d4
agents: [explorer_full]
seeds: [0, 1, 2]
save_freq: 50000
eval:
  splits: [train, test, test-d4]
  curve_episodes: 100
