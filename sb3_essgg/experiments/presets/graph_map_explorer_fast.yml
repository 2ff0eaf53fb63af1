# The graph + map target, on the fast GSSG update: graph_map_explorer_fast (the GSSG encoder, the
# map explorer's memory map and scalars through the map CNN, RecurrentPPO with 2 epochs on one
# env's rollout per minibatch, rho 0.006: the best graph-only setting, graph_explorer_scalars at
# rho 0.006, with the map in place of its scalars) beside the map explorer at the same budget.
# graph_map_explorer (4-epoch update, both graphs) trains 90 min a seed on this machine; this one
# trains 2.1x as fast (bench/registry_throughput.py beside two training jobs: 92 against 43 env
# steps/s; the map explorer 313, graph_explorer_scalars 136), so that 3 seeds fit. 3 seeds x 200k env
# steps, deterministic actions, 100 evaluation episodes per split; the report's "Agents against
# each other" is the verdict against the map explorer on the same episodes.
description: graph + map explorer on the fast GSSG update beside the map explorer, 3 seeds x 200k
agents: [explorer_thesis, graph_map_explorer_fast]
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
