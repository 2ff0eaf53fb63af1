# Issue 14: the learned explorer (SB3 PPO, egocentric memory map, map CNN, recall reward; see
# sb3_essgg/zoo/explorer.py) beside the same baselines as the thesis agents: the random walk
# and the frontier explorer of its own mean length, random-40, spin-then-walk and the oracle.
# Thesis setting: every_step, 40-step cap, the agent chooses Stop. 3 seeds x 150k env steps
# (the learning curve of one 600k run flattens after ~100-200k), 100 evaluation episodes per
# seed and split.
description: explorer (PPO + map), 3 seeds x 150k steps, 100 eval episodes per split
agents: [explorer]
seeds: [0, 1, 2]
timesteps: 150000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test]
  deterministic: false
  train_window: 200
