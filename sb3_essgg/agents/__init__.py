"""Non-learning agents with SB3's ``predict`` interface: the reference walks (random, spin).

Each follows ``predict(observation, state=None, episode_start=None, deterministic=False)`` →
``(actions, state)`` like ``RecurrentPPO``, so it runs wherever a trained policy does.
"""

from sb3_essgg.agents.random_walk import (
    AGENTS,
    ALL_ACTIONS,
    SPIN,
    RandomWalkAgent,
    SpinThenRandomWalkAgent,
    make_agent,
)

__all__ = ["AGENTS", "ALL_ACTIONS", "SPIN", "RandomWalkAgent", "SpinThenRandomWalkAgent",
           "make_agent"]
