# explorer_thesis at rho 0.002 (not selected). Report: results/explorer/thesis_rho002/.
description: explorer_rho002, 3 seeds x 400k, deterministic
agents: [explorer_rho002]
arms:
  explorer_rho002: {base: explorer_thesis, set: {rho: 0.002}}
seeds: [0, 1, 2]
save_freq: 50000
eval:
  curve_episodes: 100
