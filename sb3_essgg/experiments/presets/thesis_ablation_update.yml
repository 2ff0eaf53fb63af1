# The ablation of the thesis protocol (presets/thesis.yml), one element at a time, on
# A2C-LSTM x 2 seeds: the thesis protocol with SB3-style updates (40-step rollouts across
# episodes, the time-limit bootstrap): what the update rule alone moves.
# Compare its report with the thesis preset's a2c_lstm seeds 0-1 (same seeds, same episodes).
# The warm start alone: the thesis preset with and without --imitation-warm-start.
description: A2C-LSTM, thesis protocol with SB3-style n-step updates, 2 seeds
agents: [a2c_lstm]
seeds: [0, 1]
episodes: 10000
overrides: {n_episodes: null}
save_freq: 20000
eval:
  episodes: 300
  train_window: 2000
