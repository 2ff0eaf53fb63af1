# Benchmark, thesis setting with DAgger: explorer_dagger as the explorer_thesis benchmark.
# Report: results/explorer/dagger/.
description: explorer_dagger, 3 seeds, learning curve, test-d4
agents: [explorer_dagger]
seeds: [0, 1, 2]
save_freq: 50000
eval:
  splits: [train, test, test-d4]
  curve_episodes: 100
