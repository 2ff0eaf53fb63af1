# The first explorer runs (results/explorer/A_* to F_*, one seed each, each at its own budget):
# rho 0.01 and 0.005 (explorer_rho_selection's arms), the 8 grid symmetries of the train
# kitchens, and the env's thesis reward (eq. 17-19) instead of the recall reward.
description: explorer runs A-E, 1 seed each at the agent's budget
agents: [explorer_rho01, explorer_rho005, explorer_d4, explorer_thesis_reward]
arms:
  explorer_d4: {base: explorer_thesis, set: {rho: 0.005, augment: true}, deterministic: false}
  explorer_thesis_reward: {base: explorer_thesis, set: {reward: thesis, rho: 0.014, n_timesteps: 300000}, deterministic: false}
seeds: [0]
save_freq: 100000
