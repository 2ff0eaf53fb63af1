"""sb3-essgg: Stable-Baselines3 plugin for Embodied Semantic Scene Graph Generation.

Importing the package registers the Gymnasium environments ``ESSGG-v0``,
``ESSGG-CachedVision-v0``, ``ESSGG-Explorer-v0`` and ``ESSGG-Agent-v0`` (Gymnasium ≥ 1.0 no
longer reads entry points, so registration happens here; the rl-zoo takes ``--gym-packages
sb3_essgg``).
"""

import sys

import gymnasium as gym

__version__ = "0.1.0"

ENV_ID = "ESSGG-v0"
#: ``ESSGG-v0`` with frozen ResNet18 features cached per pose (``CachedVisionWrapper``): the
#: observation layout of the cached-vision variants (``agent_hyperparams(NAME, vision="cached")``).
CACHED_VISION_ENV_ID = "ESSGG-CachedVision-v0"
#: ``ESSGG-v0`` in the explorers' ``ExplorerObservation`` (memory map + scalars): the observation
#: layout of the ``explorer_*`` agents of the registry.
EXPLORER_ENV_ID = "ESSGG-Explorer-v0"
#: ``ESSGG-v0`` as a registry agent trains on it: ``gym.make(AGENT_ENV_ID, agent=NAME)`` (its
#: wrappers and env kwargs), the env every registry agent's checkpoint loads with.
AGENT_ENV_ID = "ESSGG-Agent-v0"

# The env enforces its own ``max_steps`` (truncation), so no TimeLimit wrapper is added.
if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="sb3_essgg.envs.essgg_env:ESSGGEnv")
if CACHED_VISION_ENV_ID not in gym.registry:
    gym.register(id=CACHED_VISION_ENV_ID,
                 entry_point="sb3_essgg.features.vision_cache:make_cached_vision_env")
if EXPLORER_ENV_ID not in gym.registry:
    gym.register(id=EXPLORER_ENV_ID, entry_point="sb3_essgg.envs.explorer_obs:make_explorer_env")

if AGENT_ENV_ID not in gym.registry:
    gym.register(id=AGENT_ENV_ID, entry_point="sb3_essgg.checkpoints:make_agent_env")

if "rl_zoo3" in sys.modules:  # the zoo imports its --gym-packages: stop a command it cannot run
    from sb3_essgg.zoo.defaults import check_zoo_train_command

    check_zoo_train_command((ENV_ID, CACHED_VISION_ENV_ID, EXPLORER_ENV_ID))

__all__ = ["AGENT_ENV_ID", "CACHED_VISION_ENV_ID", "ENV_ID", "EXPLORER_ENV_ID", "__version__"]
