# graph_explorer_scalars at rho 0.004. Report: results/graph-explorer/.
description: graph_explorer_scalars with rho 0.004, 3 seeds x 200k
agents: [graph_explorer_scalars]
set: {rho: 0.004}
seeds: [0, 1, 2]
timesteps: 200000
save_freq: 50000
eval:
  splits: [train, test, test-d4]
