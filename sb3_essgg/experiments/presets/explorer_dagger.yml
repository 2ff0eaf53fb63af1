# Benchmark, thesis setting with DAgger: explorer_dagger (explorer_thesis's PPO, map and recall
# reward, rho 0.003; its first 40k env steps are DAgger with the oracle expert in 4 rounds, then
# PPO with a cloning term decaying over 100k steps), everything else as the explorer_thesis
# benchmark: 3 seeds x 400k env steps (DAgger's included), deterministic actions, checkpoints
# every 50k for the learning curve, 100 episodes per seed and split, and the 24 symmetric test
# layouts (test-d4). Report: results/explorer/dagger/.
description: explorer with DAgger (oracle), 3 seeds x 400k steps, deterministic, 100 eval episodes
agents: [explorer_dagger]
seeds: [0, 1, 2]
timesteps: 400000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test, test-d4]  # test-d4: the 24 symmetric test layouts, evaluation only
  deterministic: true
  train_window: 200
  curve_episodes: 100
