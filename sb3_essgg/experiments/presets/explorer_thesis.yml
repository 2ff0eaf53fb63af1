# Benchmark, thesis setting: explorer_thesis (3 seeds, its 400k steps, deterministic actions)
# beside the equal-length walk and frontier, random-40, spin and the oracle; checkpoints every
# 50k for the learning curve. Report: results/explorer/thesis/.
description: explorer_thesis, 3 seeds, learning curve, test-d4
agents: [explorer_thesis]
seeds: [0, 1, 2]
save_freq: 50000
eval:
  splits: [train, test, test-d4]  # test-d4: the 24 symmetric test layouts, evaluation only
  curve_episodes: 100
