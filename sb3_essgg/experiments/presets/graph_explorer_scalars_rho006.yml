# graph_explorer_scalars with the recall reward's per-step cost rho 0.01 -> 0.006. Why: at rho
# 0.01 the agent's scalars made it reach the same recall in fewer steps (seed 0: train 0.921 at
# 13.6 against graph_explorer_gssg's 0.914 at 15.4), and a smaller rho pays for the longer
# episodes that higher recall needs (the target: train >= 0.95, test >= 0.97 at <= 25 steps).
# Same budget and evaluation as graph_explorer_scalars; its own OUT, since the runs keep the
# registry name.
description: graph_explorer_scalars with rho 0.006, 3 seeds x 200k
agents: [graph_explorer_scalars]
seeds: [0, 1, 2]
timesteps: 200000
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
