"""Ablation preset of ``hyperparams/explorer.py``: as it, but RecallReward rho 0.005 (longer
episodes).

``python train.py --algo ppo --env ESSGG-v0 --conf-file hyperparams/explorer_rho005.py -n 1000000
-f logs --seed 0``
"""

from sb3_essgg.zoo.explorer import explorer_hyperparams

hyperparams = explorer_hyperparams(rho=0.005, beta=0.1, reward="recall", augment=False)
