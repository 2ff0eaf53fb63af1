"""Registry entry ``reinforce_lstm`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).

``python train.py --algo reinforce --env ESSGG-v0 --conf-file hyperparams/reinforce_lstm.py``
"""

from sb3_essgg.zoo.registry import registry_hyperparams

hyperparams = registry_hyperparams("reinforce_lstm")
