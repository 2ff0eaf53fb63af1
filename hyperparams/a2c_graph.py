"""Registry entry ``a2c_graph`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).

``python train.py --algo a2c --env ESSGG-v0 --conf-file hyperparams/a2c_graph.py``
"""

from sb3_essgg.zoo.registry import registry_hyperparams

hyperparams = registry_hyperparams("a2c_graph")
