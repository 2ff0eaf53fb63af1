# graph_explorer_gssg (the GSSG alone, 2 PPO epochs on one env's rollout per minibatch: the
# graph agent fast enough for the speed target) with the recall reward's per-step cost rho
# 0.003 -> 0.006. Why: it never learned Stop at rho 0.003 (every episode to the 40-step cap), nor
# with the entropy coefficient 0.001 (graph_explorer_gssg_ent); on the train kitchens the
# frontier explorer gains 0.024 Node Recall from 26 to 40 steps (0.926 -> 0.950), 0.0017 a
# step: below rho 0.003, but a margin of only 0.02 an episode for the value function to see.
# A larger rho makes stopping pay more. Same budget and evaluation as the graph_explorer
# preset (200k, deterministic, 100 episodes per split, equal-length baselines); its own OUT,
# since the runs keep the registry name.
description: graph_explorer_gssg with rho 0.006, 3 seeds x 200k
agents: [graph_explorer_gssg]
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
