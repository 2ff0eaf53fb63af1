# graph_explorer_gssg at rho 0.01. Report: results/graph-explorer/.
description: graph_explorer_gssg with rho 0.01, 3 seeds x 200k
agents: [graph_explorer_gssg]
set: {rho: 0.01}
seeds: [0, 1, 2]
timesteps: 200000
save_freq: 50000
eval:
  splits: [train, test, test-d4]
