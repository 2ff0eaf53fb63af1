# The selected graph agent, graph_explorer_scalars (rho 0.006), 3 seeds x 200k.
# Report: results/graph-explorer/.
description: graph_explorer_scalars (rho 0.006), 3 seeds x 200k
agents: [graph_explorer_scalars]
seeds: [0, 1, 2]
save_freq: 50000
eval:
  splits: [train, test, test-d4]
