# graph_explorer_scalars: the fast GSSG agent at rho 0.01 (graph_explorer_gssg_rho01, 3 seeds:
# train 0.912, test 0.944, better than the frontier on both) with the agent's own state beside
# the GSSG: whether its last move succeeded, whether its pose was visited before, t / max_steps
# and the GSSG counts (ExplorerObservation's scalars, no map). Why: its moves fail 13-24 % of
# the time (the oracle 1 %, the random walk 12 %): without a map it cannot tell a wall from free
# floor, and nothing in its input says that a move failed. Same budget and evaluation as
# graph_explorer_gssg_rho01.
description: graph_explorer_gssg at rho 0.01 with the agent's scalars, 3 seeds x 200k
agents: [graph_explorer_scalars]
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
