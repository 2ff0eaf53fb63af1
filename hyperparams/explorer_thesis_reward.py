"""Ablation preset of ``hyperparams/explorer.py``: as it, but with the env's thesis reward
(eq. 17-19, rho 0.014) instead of RecallReward.

``python train.py --algo ppo --env ESSGG-v0 --conf-file hyperparams/explorer_thesis_reward.py
-n 1000000 -f logs --seed 0``
"""

from sb3_essgg.zoo.explorer import explorer_hyperparams

hyperparams = explorer_hyperparams(rho=0.005, beta=0.1, reward="thesis", augment=False)
