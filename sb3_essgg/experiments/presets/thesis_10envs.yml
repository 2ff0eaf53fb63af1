# Thesis chapter 7 at the thesis's budget (266k env steps a run, Table 2 rho / beta, Table 8
# sizes), 4 agents x 2 seeds, with two deviations from the protocol of 7.2 to fit a 2-core CPU:
# 10 envs instead of the single worker (A2C: the same 40-step n-step rollouts, so 400 steps per
# update instead of 40; REINFORCE: its 10-episode update is collected by 10 envs at once instead
# of one after another) and graph-only observations (vision none instead of the frozen ResNet18,
# which here would have random weights: no ImageNet file can be downloaded). Evaluation as the
# thesis: 300 episodes (100 macro-episodes) per split, stochastic policy, the train table over
# the last 200 training episodes. About 50 min a run at one torch thread.
description: thesis agents at 266k steps, 2 seeds, 10 envs, graph-only, 300 eval episodes
agents: [a2c_lstm, a2c_transformer, reinforce_lstm, reinforce_transformer]
seeds: [0, 1]
timesteps: 266000
visibility_update: [every_step]
vision: none
save_freq: 20000
overrides: {n_envs: 10}
eval:
  episodes: 300
  max_steps: 40
  splits: [train, test]
  deterministic: false
  train_window: 200
