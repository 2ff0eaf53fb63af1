# From the thesis agent toward the graph explorer, one factor at a time (results/graph-explorer):
# each rung changes one thing of the rung above it. Every rung: HGT 64 x 1 layer, core 128,
# 8 envs, 200k env steps, the thesis setting, stochastic evaluation (the A2C rungs' policies stay
# near uniform, where the most likely action would repeat one move).
description: graph agent ablation, 10 rungs x 3 seeds x 200k, stochastic evaluation
agents: [graph_a2c_lstm_small, graph_a2c_lstm_recall, graph_a2c_transformer_recall,
         graph_a2c_lstm_gssg, graph_a2c_lstm_gssg_coefs, graph_a2c_gssg_ego,
         graph_ppo_gssg_world, graph_ppo_gssg_ego, graph_ppo_ego_nomem, graph_explorer_scalars]
arms:
  # thesis A2C-LSTM with SB3-style n-step updates, thesis reward, world-frame nodes, both graphs
  graph_a2c_lstm_small: {builder: graph_a2c, algo: recurrent_a2c, set: {sequence_model: lstm}}
  graph_a2c_lstm_recall: {base: graph_a2c_lstm_small, set: {reward: recall, rho: 0.01}}
  graph_a2c_transformer_recall: {base: graph_a2c_lstm_recall, set: {sequence_model: transformer}}
  graph_a2c_lstm_gssg: {base: graph_a2c_lstm_recall, set: {graphs: [gssg]}}
  graph_a2c_lstm_gssg_coefs: {base: graph_a2c_lstm_gssg, set: {ent_coef: 0.01, normalize_advantage: true}}
  graph_a2c_gssg_ego: {base: graph_a2c_lstm_gssg_coefs, set: {node_frame: egocentric}}
  graph_ppo_gssg_world: {base: graph_explorer_scalars, unset: [with_scalars], set: {rho: 0.01, node_frame: world}}
  graph_ppo_gssg_ego: {base: graph_ppo_gssg_world, set: {node_frame: egocentric}}
  graph_ppo_ego_nomem: {base: graph_ppo_gssg_ego, algo: ppo, unset: [lstm_policy], set: {lstm: false}}
  graph_explorer_scalars: {base: graph_explorer_scalars, set: {rho: 0.01}}
seeds: [0, 1, 2]
timesteps: 200000
save_freq: 50000
eval:
  deterministic: false
