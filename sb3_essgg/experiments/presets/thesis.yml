# Thesis chapter 7: the 2×2 ablation (A2C / REINFORCE × LSTM / Transformer), 10 seeds each, on
# the thesis code's protocol (sb3_essgg.zoo.thesis): the thesis's visibility on every kitchen,
# one update after every episode (A2C: Monte-Carlo returns, the cap as the end; REINFORCE:
# returns normalised within the episode), one softmax over the 15 actions, the ten training
# kitchens in a fixed order, a single worker, 1000 macro-episodes = 10,000 episodes (400k env
# steps only cap them), Table 2 rho / beta and Table 8 sizes. Exact with
# --imitation-warm-start ENCODER.pt (the encoder of imitation.pretrain, thesis 6.4.2).
# Graph-only (vision none): the thesis fine-tunes an ImageNet ResNet18, whose weights cannot be
# downloaded here; with them in the torch hub cache, vision: cached adds frozen features.
# Evaluation as the thesis: 100 macro-episodes (300 episodes) per split, stochastic policy; the
# train table averages the last 2000 training episodes (its last 200 macro-episodes).
description: the thesis protocol, 4 agents x 10 seeds x 10,000 episodes
agents: [a2c_lstm, a2c_transformer, reinforce_lstm, reinforce_transformer]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
episodes: 10000
save_freq: 20000
eval:
  episodes: 300
  train_window: 2000
