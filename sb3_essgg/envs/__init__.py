"""Gymnasium environments: ``ESSGG-v0`` and its GSSG / observation machinery."""

from sb3_essgg.envs.graph_state import VISIBILITY_MODES, GraphState, RewardConfig
from sb3_essgg.envs.observation import GraphLayout

__all__ = ["VISIBILITY_MODES", "GraphLayout", "GraphState", "RewardConfig"]
