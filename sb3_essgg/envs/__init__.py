"""Gymnasium environments: ``ESSGG-v0`` and its GSSG / observation machinery."""

from sb3_essgg.envs.explorer_obs import ExplorerObservation
from sb3_essgg.envs.explorer_reward import RecallReward
from sb3_essgg.envs.graph_state import VISIBILITY_MODES, GraphState, RewardConfig
from sb3_essgg.envs.observation import GraphLayout, decode_graph

__all__ = ["VISIBILITY_MODES", "ExplorerObservation", "GraphLayout", "GraphState", "RecallReward",
           "RewardConfig", "decode_graph"]
