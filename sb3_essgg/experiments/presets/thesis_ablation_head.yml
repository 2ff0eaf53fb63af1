# The ablation of the thesis protocol (presets/thesis.yml), one element at a time, on
# A2C-LSTM x 2 seeds: the thesis protocol with two independent action heads (move, rotate) instead
# of one softmax over the 15 pairs: what the action head alone moves.
# Compare its report with the thesis preset's a2c_lstm seeds 0-1 (same seeds, same episodes).
# The warm start alone: the thesis preset with and without --imitation-warm-start.
description: A2C-LSTM, thesis protocol with two independent action heads, 2 seeds
agents: [a2c_lstm]
seeds: [0, 1]
episodes: 10000
overrides: {policy_kwargs: {joint_action: false}}
save_freq: 20000
eval:
  episodes: 300
  train_window: 2000
