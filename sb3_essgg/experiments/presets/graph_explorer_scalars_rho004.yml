# graph_explorer_scalars with the recall reward's per-step cost rho 0.01 -> 0.004. Why: at rho
# 0.006 its episodes took 17.3 (train) and 15.8 (test) steps, 0.008 and 0.006 below the recall
# target (train >= 0.95, test >= 0.97 at <= 25 steps); the frontier explorer still gains 0.02-
# 0.03 Node Recall from 17 to 25 steps, more than rho 0.004 charges for those steps (0.032).
# Same budget and evaluation as graph_explorer_scalars; its own OUT, since the runs keep the
# registry name.
description: graph_explorer_scalars with rho 0.004, 3 seeds x 200k
agents: [graph_explorer_scalars]
seeds: [0, 1, 2]
timesteps: 200000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {env_wrapper: {sb3_essgg.envs.explorer_reward.RecallReward: {rho: 0.004}}}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test, test-d4]
  deterministic: true
  train_window: 200
