# Graph explorers (HGT extractor + LSTM, RecurrentPPO, recall reward; zoo/graph_explorer.py) in
# the thesis setting (every_step, 40-step cap, Stop chosen): egocentric against world-frame node
# features, 3 seeds x 200k env steps, deterministic actions (fixed beforehand, as the selected
# map explorer), 100 evaluation episodes per split beside the equal-length random walk and
# frontier; the layout-symmetry split as the map explorer's benchmark.
description: graph explorers, egocentric vs world node features, 3 seeds x 200k
agents: [graph_explorer_ego, graph_explorer_world]
seeds: [0, 1, 2]
timesteps: 200000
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
