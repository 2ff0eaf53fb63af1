"""Strict-setting preset: as ``hyperparams/explorer.py``, but with
``visibility_update="once_per_position"`` (the spin-in-place loophole closed).

``python train.py --algo ppo --env ESSGG-v0 --conf-file hyperparams/explorer_strict.py -n 1000000
-f logs --seed 0``
"""

from sb3_essgg.zoo.explorer import explorer_hyperparams

hyperparams = explorer_hyperparams(rho=0.005, beta=0.1, reward="recall", augment=False,
                                   visibility_update="once_per_position")
