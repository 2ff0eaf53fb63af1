# The graph agents with the range sensor's free-floor input: graph_explorer_scalars with the
# frontier count among its scalars, graph_map_explorer_fast with the map's free-floor and
# frontier channels. One change each from the registry agent. Report: results/graph-explorer/.
description: graph agents with the free-space input, 3 seeds x 200k
agents: [graph_explorer_scalars_free_space, graph_map_explorer_free_space]
arms:
  graph_explorer_scalars_free_space: {base: graph_explorer_scalars, set: {free_space: true}}
  graph_map_explorer_free_space: {base: graph_map_explorer_fast, set: {free_space: true}}
seeds: [0, 1, 2]
save_freq: 50000
eval:
  splits: [train, test, test-d4]
