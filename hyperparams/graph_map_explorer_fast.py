"""Registry entry ``graph_map_explorer_fast`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).

``python train.py --algo ppo_lstm --env ESSGG-v0 --conf-file hyperparams/graph_map_explorer_fast.py``
"""

from sb3_essgg.zoo.registry import registry_hyperparams

hyperparams = registry_hyperparams("graph_map_explorer_fast")
