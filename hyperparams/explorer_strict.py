"""Registry entry ``explorer_strict`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).

``python train.py --algo ppo --env ESSGG-v0 --conf-file hyperparams/explorer_strict.py``
"""

from sb3_essgg.zoo.registry import registry_hyperparams

hyperparams = registry_hyperparams("explorer_strict")
