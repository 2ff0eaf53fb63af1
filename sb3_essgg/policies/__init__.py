"""Thesis navigation policies: a sequence core (LSTM / causal Transformer / none) over
:class:`~sb3_essgg.features.ESSGGExtractor` features, a shared MLP trunk and two heads."""

from sb3_essgg.policies.cores import (
    SEQUENCE_MODELS,
    CachedEncoderLayer,
    IdentityCore,
    LSTMCore,
    SeqState,
    TransformerCore,
    make_core,
)
from sb3_essgg.policies.policy import SequenceActorCriticPolicy, ThesisTrunk

__all__ = ["SEQUENCE_MODELS", "CachedEncoderLayer", "IdentityCore", "LSTMCore", "SeqState",
           "SequenceActorCriticPolicy", "ThesisTrunk", "TransformerCore", "make_core"]
