# A probe: SB3-contrib RecurrentPPO + the ESSGG extractor + LSTM 2 x 512 on the recall reward.
description: graph agent probe (RecurrentPPO + HGT extractor + LSTM, recall reward), 1 seed x 50k
agents: [graph_ppo_lstm_recall]
arms:
  graph_ppo_lstm_recall: {base: ppo_lstm, set: {reward: recall, rho: 0.003}}
seeds: [0]
timesteps: 50000
save_freq: 25000
