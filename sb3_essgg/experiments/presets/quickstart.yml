# Quick start (<= 5 min on 2 CPU cores): explorer_quick (explorer_thesis's PPO + memory map +
# recall reward, 50k steps), then 100 test episodes beside the equal-length random walk and
# frontier; the verdicts are printed and in report/report.md.
description: explorer (quick), 1 seed x 50k steps, deterministic, 100 test episodes
agents: [explorer_quick]
seeds: [0]
save_freq: 50000
eval:
  splits: [test]
  plots: 1
