"""Registry entry ``a2c_transformer`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).

``python train.py --algo recurrent_a2c --env ESSGG-v0 --conf-file hyperparams/a2c_transformer.py``
"""

from sb3_essgg.zoo.registry import registry_hyperparams

hyperparams = registry_hyperparams("a2c_transformer")
