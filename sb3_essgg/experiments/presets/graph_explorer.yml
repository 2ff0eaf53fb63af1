# Graph explorers (HGT extractor + LSTM, RecurrentPPO, recall reward rho 0.003) beside the map
# explorer at the same budget, thesis setting, deterministic actions: the graphs in the agent's
# frame, half the PPO update work, the GSSG alone (2 epochs on one env's rollout a minibatch;
# with ego's 4 epochs), graphs + map. Report: results/graph-explorer/.
description: map, graph (4 and 2 PPO epochs, GSSG only) and graph + map explorers, 3 seeds x 200k
agents: [explorer_thesis, graph_explorer_ego, graph_explorer_fast, graph_explorer_gssg,
         graph_explorer_gssg_e4, graph_map_explorer]
arms:
  graph_explorer_ego: {builder: graph_explorer, algo: ppo_lstm, set: {node_frame: egocentric}, deterministic: true}
  graph_explorer_fast: {base: graph_explorer_ego, set: {n_epochs: 2, batch_envs: 4, lstm_policy: sb3_essgg.policies.recurrent_ppo.SegmentedLstmPolicy}}
  graph_explorer_gssg: {base: graph_explorer_ego, set: {graphs: [gssg], n_epochs: 2, batch_envs: 1, lstm_policy: sb3_essgg.policies.recurrent_ppo.SegmentedLstmPolicy}}
  graph_explorer_gssg_e4: {base: graph_explorer_ego, set: {graphs: [gssg], lstm_policy: sb3_essgg.policies.recurrent_ppo.SegmentedLstmPolicy}}
  graph_map_explorer: {base: graph_explorer_ego, set: {with_map: true}}
seeds: [0, 1, 2]
timesteps: 200000
save_freq: 50000
eval:
  splits: [train, test, test-d4]
