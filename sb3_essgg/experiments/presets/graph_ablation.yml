# From the thesis agent toward the graph explorer, one factor at a time (results/graph-explorer):
#   graph_a2c_lstm_small          thesis A2C-LSTM, thesis reward, world-frame nodes, both graphs
#   graph_a2c_lstm_recall         + the recall reward rho 0.01                 (reward)
#   graph_a2c_transformer_recall    the same with the causal Transformer      (LSTM vs Transformer)
#   graph_a2c_lstm_gssg           + the GSSG alone (one HGT encoder)           (graphs)
#   graph_a2c_lstm_gssg_coefs     + PPO's entropy coefficient 0.01, normalised advantages
#   graph_ppo_gssg_world          + RecurrentPPO instead of A2C                (algorithm)
#   graph_ppo_gssg_ego            + egocentric node features                   (node features)
#   graph_ppo_ego_nomem             the same without the LSTM                  (memory)
#   graph_explorer_scalars        + the agent's own state (last move succeeded, visited, ...)
# Every rung: HGT 64 x 1 layer, core 128, 8 envs, 200k env steps, 3 seeds, the thesis setting
# (every_step, 40-step cap, Stop chosen). The PPO rungs use graph_explorer_gssg's update (2
# epochs, one env's rollout a minibatch), which trains them as fast as the A2C rungs (15-20 min
# a run on one thread). Stochastic actions in evaluation for all rungs (the thesis's protocol;
# the A2C rungs' policies stay near uniform, where the most likely action would repeat one
# move), 100 episodes per split beside the equal-length walk and frontier.
description: graph agent ablation, 9 rungs x 3 seeds x 200k, stochastic evaluation
agents: [graph_a2c_lstm_small, graph_a2c_lstm_recall, graph_a2c_transformer_recall,
         graph_a2c_lstm_gssg, graph_a2c_lstm_gssg_coefs, graph_ppo_gssg_world,
         graph_ppo_gssg_ego, graph_ppo_ego_nomem, graph_explorer_scalars]
seeds: [0, 1, 2]
timesteps: 200000
visibility_update: [every_step]
vision: none
save_freq: 50000
overrides: {}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test]
  deterministic: false
  train_window: 200
