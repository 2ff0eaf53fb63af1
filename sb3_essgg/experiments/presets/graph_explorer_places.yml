# graph_explorer_places: the scalars agent at rho 0.006 (graph_explorer_scalars_rho006) with a
# third HGT encoder over the agent's place graph (envs/place_graph.py: the cells it stood on or
# failed to enter). Why: at rho 0.006 it missed the recall target (train >= 0.95, test >= 0.97
# at <= 25 steps) by 0.008 / 0.006, and at rho 0.004 longer episodes did not raise recall
# (train 0.932 at 22.0 steps, 2 seeds): the extra steps are not spent where nothing has been
# seen, and a fifth of its moves fail. The GSSG says which objects were seen, not where the agent
# has been. Same budget and evaluation as graph_explorer_scalars_rho006.
description: graph_explorer_places (rho 0.006), 3 seeds x 200k
agents: [graph_explorer_places]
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
