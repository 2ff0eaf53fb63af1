# The choice of rho for the thesis setting, on the train kitchens: 0.01, 0.005 and 0.003
# (explorer_thesis) at 150k steps, stochastic actions. Report: results/explorer/rho_selection_150k/.
description: explorer rho 0.01 / 0.005 / 0.003, 3 seeds x 150k, stochastic
agents: [explorer_rho01, explorer_rho005, explorer_thesis]
arms:
  explorer_rho005: {base: explorer_thesis, set: {rho: 0.005, n_timesteps: 600000}, deterministic: false}
  explorer_rho01: {base: explorer_rho005, set: {rho: 0.01}}
seeds: [0, 1, 2]
timesteps: 150000
save_freq: 50000
eval:
  deterministic: false
