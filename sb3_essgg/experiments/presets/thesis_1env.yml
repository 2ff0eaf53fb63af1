# The effect of thesis_10envs's first deviation: A2C-LSTM seed 0 at 266k steps with the thesis's
# single worker (n_envs 1, 40 steps per update) instead of 10 envs; everything else as
# thesis_10envs (graph-only, 300 evaluation episodes per split, stochastic policy). Compare its
# report with thesis_10envs's a2c_lstm seed 0. About 2-2.5 h at one torch thread.
description: A2C-LSTM at 266k steps with one env (the thesis's worker count), seed 0
agents: [a2c_lstm]
seeds: [0]
timesteps: 266000
visibility_update: [every_step]
vision: none
save_freq: 20000
overrides: {}
eval:
  episodes: 300
  max_steps: 40
  splits: [train, test]
  deterministic: false
  train_window: 200
