# The node frame under A2C: graph_ablation's rung 2C (A2C-LSTM on the GSSG alone, recall reward
# rho 0.01, entropy 0.01, normalised advantages) with egocentric node features, so that the frame
# is separated from the switch to RecurrentPPO (rung 3 -> 4 of graph_ablation changes it after
# that switch). The same budget and evaluation as graph_ablation (200k, stochastic actions, 100
# episodes per split, equal-length baselines); archive it into graph_ablation's archive to read
# it against every rung in one report.
description: graph_ablation rung 2C with egocentric node features, 3 seeds x 200k
agents: [graph_a2c_gssg_ego]
seeds: [0, 1, 2]
timesteps: 200000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test]
  deterministic: false
  train_window: 200
