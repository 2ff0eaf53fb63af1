# graph_explorer_scalars (rho 0.006) trained on to 400k (--extend over the 200k runs).
description: graph_explorer_scalars (rho 0.006) trained on to 400k, 3 seeds
agents: [graph_explorer_scalars]
seeds: [0, 1, 2]
timesteps: 400000
save_freq: 50000
eval:
  splits: [train, test, test-d4]
