# graph_explorer_gssg with PPO's entropy coefficient 0.001 (0.01). Report: results/graph-explorer/.
description: graph_explorer_gssg with ent_coef 0.001, 3 seeds x 200k
agents: [graph_explorer_gssg]
seeds: [0, 1, 2]
save_freq: 50000
overrides: {ent_coef: 0.001}
eval:
  splits: [train, test, test-d4]
