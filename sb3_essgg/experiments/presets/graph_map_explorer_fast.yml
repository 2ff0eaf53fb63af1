# The graph + map agent on the fast GSSG update beside the map explorer at 200k.
# Report: results/graph-explorer/.
description: graph + map explorer on the fast GSSG update beside the map explorer, 3 seeds x 200k
agents: [explorer_thesis, graph_map_explorer_fast]
seeds: [0, 1, 2]
timesteps: 200000
save_freq: 50000
eval:
  splits: [train, test, test-d4]
