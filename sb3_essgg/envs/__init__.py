"""Gymnasium environments: ``ESSGG-v0`` (:class:`ESSGGEnv`) and its GSSG / observation
machinery."""

from sb3_essgg.envs.essgg_env import ESSGGEnv
from sb3_essgg.envs.explorer_obs import ExplorerObservation
from sb3_essgg.envs.explorer_reward import RecallReward
from sb3_essgg.envs.graph_state import VISIBILITY_MODES, GraphState, RewardConfig
from sb3_essgg.envs.observation import GraphLayout, LSSGCache

__all__ = ["VISIBILITY_MODES", "ESSGGEnv", "ExplorerObservation", "GraphLayout", "GraphState",
           "LSSGCache", "RecallReward", "RewardConfig"]
