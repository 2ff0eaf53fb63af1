"""Registry entry ``graph_a2c_gssg_ego`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).

``python train.py --algo recurrent_a2c --env ESSGG-v0 --conf-file hyperparams/graph_a2c_gssg_ego.py``
"""

from sb3_essgg.zoo.registry import registry_hyperparams

hyperparams = registry_hyperparams("graph_a2c_gssg_ego")
