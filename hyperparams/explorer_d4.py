"""Ablation preset: as ``hyperparams/explorer.py`` (RecallReward rho 0.005), but trained on
the 10 training kitchens under the 8 grid symmetries (80 scenes; evaluation uses the originals).

``python train.py --algo ppo --env ESSGG-v0 --conf-file hyperparams/explorer_d4.py -n 1000000
-f logs --seed 0``
"""

from sb3_essgg.zoo.explorer import explorer_hyperparams

hyperparams = explorer_hyperparams(rho=0.005, beta=0.1, reward="recall", augment=True)
