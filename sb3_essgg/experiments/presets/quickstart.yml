# Quick start (<= 5 min on 2 CPU cores): the agent that works, the explorer of the thesis setting
# (registry entry explorer_quick: explorer_thesis's PPO + memory map + recall reward, rho 0.003,
# trained 50k env steps with 4 envs x 128 steps so that it gets ~100 PPO updates), then 100
# evaluation episodes on the test kitchens FloorPlan13-15 beside the random walk and the frontier
# explorer of its own mean length (the verdicts are printed and in report/report.md) and the
# no-learning baselines. Deterministic actions, as selected for explorer_thesis. One seed: a
# demonstration, not a result. `python -m sb3_essgg.experiments.ablation --preset quickstart
# --out OUT --workers 2`: 2 min 04 s on the 2-core CPU VM with nothing else running (load 1.1),
# 4 min 56 s with 30 episodes at load 2.7-5.7.
description: explorer (quick), 1 seed x 50k steps, deterministic, 100 test episodes
agents: [explorer_quick]
seeds: [0]
timesteps: 50000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {}
eval:
  episodes: 100
  max_steps: 40
  splits: [test]
  deterministic: true
  train_window: 200
  plots: 1
