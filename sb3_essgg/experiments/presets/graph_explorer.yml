# Graph explorers (HGT extractor + LSTM, RecurrentPPO, recall reward; zoo/graph_explorer.py)
# beside the map explorer at the same budget, in the thesis setting (every_step, 40-step cap,
# Stop chosen): explorer_thesis (map only), graph_explorer_ego (graphs only, egocentric node
# features), graph_explorer_fast (the same with half the PPO update work), graph_explorer_gssg
# (the GSSG alone, 2 epochs on small minibatches: the fast one), graph_explorer_gssg_e4 (the
# GSSG alone with ego's 4-epoch update) and graph_map_explorer (both).
# 3 seeds x 200k env steps each, deterministic actions
# (fixed beforehand, as the map explorer's benchmark), 100 evaluation episodes per split beside
# the equal-length random walk and frontier; the report's "Agents against each other" compares
# the six on the same episodes.
description: map, graph (4 and 2 PPO epochs, GSSG only) and graph + map explorers, 3 seeds x 200k
agents: [explorer_thesis, graph_explorer_ego, graph_explorer_fast, graph_explorer_gssg,
         graph_explorer_gssg_e4, graph_map_explorer]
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
