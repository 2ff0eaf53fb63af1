# Benchmark, strict setting (once_per_position): explorer_strict, 3 seeds, its 400k steps.
# Report: results/explorer/strict_rho003/.
description: explorer_strict, 3 seeds, learning curve
agents: [explorer_strict]
seeds: [0, 1, 2]
save_freq: 50000
eval:
  curve_episodes: 100
