"""Strict-setting preset chosen on the train kitchens (2026-12-18): as
``hyperparams/explorer_strict.py`` (``visibility_update="once_per_position"``), but with the
recall reward's ρ 0.003 per step (ablation preset ``explorer_strict_rho003``: 3 seeds × 400k,
train 0.963 vs 0.958 for ρ 0.005 at 300k; ``results/explorer/strict_rho003/``).

``python train.py --algo ppo --env ESSGG-v0 --conf-file hyperparams/explorer_strict_rho003.py
-n 400000 -f logs --seed 0``
"""

from sb3_essgg.zoo.explorer import explorer_hyperparams

hyperparams = explorer_hyperparams(rho=0.003, beta=0.1, reward="recall", augment=False,
                                   visibility_update="once_per_position")
