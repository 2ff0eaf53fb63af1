# graph_explorer_scalars_rho006 trained on from 200k to 400k env steps, the map explorer's own
# budget (explorer_thesis: 0.948 / 0.973 at 200k, 0.963 / 0.966 at 400k). Why: at 200k it missed
# the recall target by 0.008 / 0.006 (train >= 0.95, test >= 0.97 at <= 25 steps). Copy the
# rho006 OUT and run this preset with --extend (experiments/extend.py): the same runs, one more
# training segment, evaluated again on the same episodes.
description: graph_explorer_scalars with rho 0.006 trained on to 400k, 3 seeds
agents: [graph_explorer_scalars]
seeds: [0, 1, 2]
timesteps: 400000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {env_wrapper: {sb3_essgg.envs.explorer_reward.RecallReward: {rho: 0.006}}}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test, test-d4]
  deterministic: true
  train_window: 200
