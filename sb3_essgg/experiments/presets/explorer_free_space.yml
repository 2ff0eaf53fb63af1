# explorer_thesis with a floor-level range sensor in its map (seen-free / seen-blocked /
# frontier channels and a frontier-count scalar; envs/explorer_obs.py free_space), as the
# explorer_thesis benchmark. Report: results/explorer/.
description: explorer_thesis with the free-space channels, 3 seeds, learning curve, test-d4
agents: [explorer_free_space]
arms:
  explorer_free_space: {base: explorer_thesis, set: {free_space: true}}
seeds: [0, 1, 2]
save_freq: 50000
eval:
  splits: [train, test, test-d4]
  curve_episodes: 100
