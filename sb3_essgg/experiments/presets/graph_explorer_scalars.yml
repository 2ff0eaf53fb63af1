# graph_explorer_gssg at rho 0.01 with the agent's own state as scalars (last move succeeded,
# pose visited, t / max_steps, GSSG counts). Report: results/graph-explorer/.
description: graph_explorer_scalars at rho 0.01, 3 seeds x 200k
agents: [graph_explorer_scalars]
set: {rho: 0.01}
seeds: [0, 1, 2]
save_freq: 50000
eval:
  splits: [train, test, test-d4]
