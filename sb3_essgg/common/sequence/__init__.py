"""Shared machinery of the sequence-policy algorithms (``recurrent_a2c``, ``reinforce``): the
on-policy base class with memory bookkeeping, and the rollout / episode buffers."""

from sb3_essgg.common.sequence.base import SequenceOnPolicyAlgorithm
from sb3_essgg.common.sequence.buffers import (
    EpisodeBatch,
    EpisodeBuffer,
    SequenceRolloutBuffer,
    SequenceSamples,
    discounted_returns,
)

__all__ = ["EpisodeBatch", "EpisodeBuffer", "SequenceOnPolicyAlgorithm",
           "SequenceRolloutBuffer", "SequenceSamples", "discounted_returns"]
