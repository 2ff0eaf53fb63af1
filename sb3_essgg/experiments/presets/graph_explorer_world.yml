# graph_explorer_ego with the thesis's world-frame node features (docs/graph-explorer.md).
description: graph_explorer_world, 1 seed x 200k
agents: [graph_explorer_world]
arms:
  graph_explorer_world: {builder: graph_explorer, algo: ppo_lstm, set: {node_frame: world}, deterministic: true}
seeds: [0]
save_freq: 50000
eval:
  splits: [train, test, test-d4]
