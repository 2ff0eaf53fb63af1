"""Thesis navigation policies: a sequence core (LSTM / causal Transformer / none) over
:class:`~sb3_essgg.features.ESSGGExtractor` features, a shared MLP trunk and two heads."""

from sb3_essgg.policies.policy import SequenceActorCriticPolicy, ThesisTrunk
from sb3_essgg.policies.sequence import (
    SEQUENCE_MODELS,
    CachedEncoderLayer,
    IdentityCore,
    LSTMCore,
    SeqState,
    TransformerCore,
    make_core,
)

__all__ = ["SEQUENCE_MODELS", "CachedEncoderLayer", "IdentityCore", "LSTMCore", "SeqState",
           "SequenceActorCriticPolicy", "ThesisTrunk", "TransformerCore", "make_core"]
