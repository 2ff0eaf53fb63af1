"""REINFORCE with batch-normalised returns (thesis 5.1, eq. 8); zoo name ``reinforce``."""

from sb3_essgg.reinforce.reinforce import REINFORCE, normalise_returns

__all__ = ["REINFORCE", "normalise_returns"]
