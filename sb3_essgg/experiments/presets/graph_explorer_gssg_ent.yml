# graph_explorer_gssg (the GSSG alone, 2 PPO epochs on one env's rollout per minibatch: the
# graph agent fast enough for the speed target) with the entropy coefficient 0.01 -> 0.001.
# Why: Stop is the joint action (0, 0) of the move and rotate heads, and near an episode's end
# the advantage of stopping is about rho = 0.003 per step saved, the size of the entropy bonus's
# pull (0.01 x the entropy gradient) that keeps both heads spread; the 2-epoch agents and the
# GSSG-alone agent ran every episode to the 40-step cap. Same budget and evaluation as the
# graph_explorer preset (200k, deterministic, 100 episodes per split, equal-length baselines);
# its own OUT, since the runs keep the registry name.
description: graph_explorer_gssg with ent_coef 0.001, 3 seeds x 200k
agents: [graph_explorer_gssg]
seeds: [0, 1, 2]
timesteps: 200000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {ent_coef: 0.001}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test, test-d4]
  deterministic: true
  train_window: 200
