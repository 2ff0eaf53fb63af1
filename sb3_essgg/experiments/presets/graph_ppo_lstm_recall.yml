# A first probe of a graph agent that reads the scene graphs only through ESSGGExtractor's HGT
# encoders (no map CNN): sb3-contrib RecurrentPPO with an LSTM core, trained on the explorers'
# recall reward (rho 0.003) in the thesis setting (every_step, 40-step cap, Stop chosen).
# One seed x 50k env steps, stochastic actions (fixed beforehand), 100 evaluation episodes per split beside the
# equal-length random walk and frontier. One seed: a probe, not a result.
description: graph agent probe (RecurrentPPO + HGT extractor + LSTM, recall reward), 1 seed x 50k
agents: [graph_ppo_lstm_recall]
seeds: [0]
timesteps: 50000
visibility_update: [every_step]
vision: none
save_freq: 25000
overrides: {}
eval:
  episodes: 100
  max_steps: 40
  splits: [train, test]
  deterministic: false
  train_window: 200
