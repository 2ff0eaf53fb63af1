# The graph_explorer benchmark at the map explorer's budget (400k): copy graph_explorer's OUT
# and run this with --extend. Report: results/graph-explorer/400k/.
description: map, graph and graph + map explorers, 3 seeds x 400k
agents: [explorer_thesis, graph_explorer_ego, graph_map_explorer]
seeds: [0, 1, 2]
timesteps: 400000
save_freq: 50000
eval:
  splits: [train, test, test-d4]
  curve_episodes: 100
