# The thesis ablation cut to fit ≤ 60 min on this 2-core machine (2 workers), evaluation
# included. What it cuts: 2 seeds instead of 10, 20k training steps instead of 266k (≈ 75
# macro-episodes), no image stream (vision "none": graphs + last action), 100 evaluation
# episodes per split instead of 300. Agents, Table 2 / Table 8 values, the visibility rule and
# the baselines are the thesis's.
description: thesis agents, 2 seeds x 20k steps, graph-only, 100 eval episodes
agents: [a2c_lstm, a2c_transformer, reinforce_lstm, reinforce_transformer]
seeds: [0, 1]
timesteps: 20000
save_freq: 5000
eval:
