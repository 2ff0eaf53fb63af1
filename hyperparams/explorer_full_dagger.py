"""Registry entry ``explorer_full_dagger`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).

``python train.py --algo dagger_ppo --env ESSGG-v0 --conf-file hyperparams/explorer_full_dagger.py``
"""

from sb3_essgg.zoo.registry import registry_hyperparams

hyperparams = registry_hyperparams("explorer_full_dagger")
