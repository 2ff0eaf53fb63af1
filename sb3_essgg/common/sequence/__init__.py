"""Shared machinery of the sequence-policy algorithms (``recurrent_a2c``, ``reinforce``): the
on-policy base class with memory bookkeeping, the rollout / episode buffers and the batches
they hand to training."""

from sb3_essgg.common.sequence.base import SequenceOnPolicyAlgorithm
from sb3_essgg.common.sequence.buffers import (
    EpisodeBuffer,
    SequenceRolloutBuffer,
    discounted_returns,
)
from sb3_essgg.common.sequence.type_aliases import EpisodeBatch, SeqState, SequenceSamples

__all__ = ["EpisodeBatch", "EpisodeBuffer", "SeqState", "SequenceOnPolicyAlgorithm",
           "SequenceRolloutBuffer", "SequenceSamples", "discounted_returns"]
