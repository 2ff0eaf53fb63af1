# The graph_explorer benchmark at the map explorer's own budget (400k env steps, as the
# explorer_thesis benchmark): explorer_thesis (map only), graph_explorer_ego (graphs only,
# egocentric node features) and graph_map_explorer (both), thesis setting (every_step, 40-step
# cap, Stop chosen), 3 seeds, deterministic actions, 100 evaluation episodes per split beside the
# equal-length random walk and frontier, learning curves over the 50k checkpoints. At 200k the
# graph explorer was still shortening its episodes (train log: 26 steps at 150k, 23 at 175k), so
# the graph explorers' runs of the graph_explorer preset continue here: copy its OUT and run this
# preset with --extend (experiments/extend.py). Report: results/graph-explorer/400k/.
description: map, graph and graph + map explorers, 3 seeds x 400k
agents: [explorer_thesis, graph_explorer_ego, graph_map_explorer]
seeds: [0, 1, 2]
timesteps: 400000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test, test-d4]
  deterministic: true
  train_window: 200
  curve_episodes: 100
