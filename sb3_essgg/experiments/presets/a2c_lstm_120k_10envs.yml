# A2C-LSTM at 120k env steps (45 % of the thesis protocol's 266k), 2 seeds, with two deviations to fit
# the 2-core machine: 10 envs instead of the thesis's single worker (the same 40-step n-step
# rollouts, so 400 steps per update instead of 40) and graph-only (vision none instead of the
# cached frozen ResNet18). 100 evaluation episodes per split, stochastic policy.
description: A2C-LSTM at 45 % of the thesis budget (120k), 10 envs, graph-only, 2 seeds
agents: [a2c_lstm]
seeds: [0, 1]
timesteps: 120000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {n_envs: 10}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test]
  deterministic: false
  train_window: 200
