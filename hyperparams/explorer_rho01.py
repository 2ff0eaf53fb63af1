"""Ablation preset of ``hyperparams/explorer.py``: as it, but RecallReward rho 0.01 per step (run A
of results/explorer: shorter episodes, ≈ 13–14 steps).

``python train.py --algo ppo --env ESSGG-v0 --conf-file hyperparams/explorer_rho01.py -n 600000
-f logs --seed 0``
"""

from sb3_essgg.zoo.explorer import explorer_hyperparams

hyperparams = explorer_hyperparams(rho=0.01, beta=0.1, reward="recall", augment=False)
