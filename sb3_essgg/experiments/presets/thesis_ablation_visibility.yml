# The ablation of the thesis protocol (presets/thesis.yml), one element at a time, on
# A2C-LSTM x 2 seeds: the thesis protocol with the recorded visibility values (FloorPlan1-12 at
# sigma 1.5, c_base 2.9): what the visibility alone moves.
# Compare its report with the thesis preset's a2c_lstm seeds 0-1 (same seeds, same episodes).
# The warm start alone: the thesis preset with and without --imitation-warm-start.
description: A2C-LSTM, thesis protocol on the recorded visibility values, 2 seeds
agents: [a2c_lstm]
seeds: [0, 1]
episodes: 10000
visibility: recorded
save_freq: 20000
eval:
  episodes: 300
  train_window: 2000
