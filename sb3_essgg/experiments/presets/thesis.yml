# Thesis chapter 7: the 2×2 ablation (A2C / REINFORCE × LSTM / Transformer), 10 seeds each.
# Protocol of 7.2: 1000 macro-episodes of the ten training kitchens (≈ 266k steps, scenes in
# cycles, single worker), Table 2 ρ / β and Table 8 sizes (sb3_essgg.zoo.thesis), frozen
# ResNet18 features cached per pose; evaluation on FloorPlan13–15 with 100 macro-episodes
# (300 episodes), stochastic policy; the train table averages the last 200 training episodes.
description: thesis protocol, 4 agents x 10 seeds
agents: [a2c_lstm, a2c_transformer, reinforce_lstm, reinforce_transformer]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
timesteps: 266000
visibility_update: [every_step]
# vision cached: the first run renders every pose of the 13 kitchens and encodes it with
# ResNet18 (~15 min on 2 cores), with random weights unless torchvision's ImageNet file is in
# the torch hub cache (a warning says so); vision none skips the image stream.
vision: cached
save_freq: 20000
overrides: {}
eval:
  episodes: 300
  max_steps: 40
  splits: [train, test]
  deterministic: false
  train_window: 200
