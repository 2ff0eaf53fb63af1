# explorer_strict at rho 0.005, 300k steps (not selected). Report: results/explorer/strict/.
description: explorer_strict_rho005, 3 seeds x 300k
agents: [explorer_strict_rho005]
arms:
  explorer_strict_rho005: {base: explorer_strict, set: {rho: 0.005, n_timesteps: 300000}}
seeds: [0, 1, 2]
save_freq: 50000
eval:
  curve_episodes: 100
