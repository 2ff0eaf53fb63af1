"""Registry entry ``ppo`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).

``python train.py --algo ppo --env ESSGG-v0 --conf-file hyperparams/ppo.py``
"""

from sb3_essgg.zoo.registry import registry_hyperparams

hyperparams = registry_hyperparams("ppo")
