# Wiring check (≤ 4 min, CI): every agent and baseline through every stage on tiny models.
# Nothing here is a result: 200 training steps on one kitchen, 10-step episodes.
description: tiny models, 1 seed x 200 steps, 3 eval episodes
agents: [a2c_lstm, a2c_transformer, reinforce_lstm, reinforce_transformer]
seeds: [0]
timesteps: 200
visibility_update: [every_step]
vision: none
save_freq: 100
overrides:
  env_kwargs: {scenes: [FloorPlan4], max_steps: 10}
  policy_kwargs:
    hidden_dim: 32
    ff_dim: 32
    trunk_arch: [32]
    net_arch: {pi: [32], vf: [32]}
    features_extractor_kwargs: {graph_hidden: 16, graph_layers: 1, vision_dim: 16,
                                action_dim: 8}
eval:
  episodes: 3
  max_steps: 10
  splits: [train, test, test-d4]  # test-d4: the 24 symmetric test layouts
  deterministic: false
  train_window: 20
  curve_episodes: 2
