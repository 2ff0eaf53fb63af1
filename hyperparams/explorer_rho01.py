"""Registry entry ``explorer_rho01`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).

``python train.py --algo ppo --env ESSGG-v0 --conf-file hyperparams/explorer_rho01.py``
"""

from sb3_essgg.zoo.registry import registry_hyperparams

hyperparams = registry_hyperparams("explorer_rho01")
