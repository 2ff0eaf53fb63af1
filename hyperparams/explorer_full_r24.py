"""Registry entry ``explorer_full_r24`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).

``python train.py --algo ppo --env ESSGG-v0 --conf-file hyperparams/explorer_full_r24.py``
"""

from sb3_essgg.zoo.registry import registry_hyperparams

hyperparams = registry_hyperparams("explorer_full_r24")
