"""Non-learning agents with SB3's ``predict`` interface: the reference walks (random, spin) and
the frontier explorer.

Each follows ``predict(observation, state=None, episode_start=None, deterministic=False)`` →
``(actions, state)`` like ``RecurrentPPO``, so it runs wherever a trained policy does.
"""

from sb3_essgg.agents.equal_length import expected_length, stop_prob_for_mean_length
from sb3_essgg.agents.frontier import FrontierExplorerAgent
from sb3_essgg.agents.random_walk import (
    AGENTS,
    ALL_ACTIONS,
    SPIN,
    RandomWalkAgent,
    SpinThenRandomWalkAgent,
    make_agent,
)

AGENTS["frontier"] = FrontierExplorerAgent  # type: ignore[assignment]  (same predict interface)

__all__ = ["AGENTS", "ALL_ACTIONS", "SPIN", "FrontierExplorerAgent", "RandomWalkAgent",
           "SpinThenRandomWalkAgent", "expected_length", "make_agent",
           "stop_prob_for_mean_length"]
