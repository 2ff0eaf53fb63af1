# graph_explorer_scalars with a third HGT encoder over the agent's place graph (cells stood on
# or failed to enter, walked and blocked edges). Report: results/graph-explorer/.
description: graph_explorer_places (rho 0.006), 3 seeds x 200k
agents: [graph_explorer_places]
arms:
  graph_explorer_places: {base: graph_explorer_scalars, set: {places: true}}
seeds: [0, 1, 2]
save_freq: 50000
eval:
  splits: [train, test, test-d4]
