"""sb3-essgg: Stable-Baselines3 plugin for Embodied Semantic Scene Graph Generation.

Importing the package registers the Gymnasium environment ``ESSGG-v0`` (Gymnasium ≥ 1.0 no
longer reads entry points, so registration happens here; the rl-zoo takes
``--gym-packages sb3_essgg``).
"""

import gymnasium as gym

__version__ = "0.1.0"

ENV_ID = "ESSGG-v0"

if ENV_ID not in gym.registry:
    # The env enforces its own ``max_steps`` (truncation), so no TimeLimit wrapper is added.
    gym.register(id=ENV_ID, entry_point="sb3_essgg.envs.essgg_env:ESSGGEnv")

__all__ = ["ENV_ID", "__version__"]
