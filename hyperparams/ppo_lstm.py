"""Registry entry ``ppo_lstm`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).

``python train.py --algo ppo_lstm --env ESSGG-v0 --conf-file hyperparams/ppo_lstm.py``
"""

from sb3_essgg.zoo.registry import registry_hyperparams

hyperparams = registry_hyperparams("ppo_lstm")
