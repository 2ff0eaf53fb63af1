"""Thesis navigation policies: a sequence core (LSTM / causal Transformer / none) over
:class:`~sb3_essgg.features.ESSGGExtractor` features, a shared MLP trunk and a policy head plus,
for actor-critic algorithms, a value head. The zoo names per algorithm are in
``sb3_essgg.recurrent_a2c.policies`` and ``sb3_essgg.reinforce.policies``.
:class:`SegmentedLstmPolicy` is sb3-contrib's RecurrentPPO LSTM policy with a faster replay."""

from sb3_essgg.policies.cores import (
    SEQUENCE_MODELS,
    CachedEncoderLayer,
    IdentityCore,
    LSTMCore,
    SeqState,
    TransformerCore,
    make_core,
)
from sb3_essgg.policies.policy import SequenceActorCriticPolicy, SequenceActorPolicy
from sb3_essgg.policies.recurrent_ppo import SegmentedLstmPolicy
from sb3_essgg.policies.trunk import ThesisTrunk
from sb3_essgg.policies.variants import (
    FeedForwardActorCriticPolicy,
    FeedForwardActorPolicy,
    LstmActorCriticPolicy,
    LstmActorPolicy,
    TransformerActorCriticPolicy,
    TransformerActorPolicy,
)

__all__ = ["SEQUENCE_MODELS", "CachedEncoderLayer", "FeedForwardActorCriticPolicy",
           "FeedForwardActorPolicy", "IdentityCore", "LSTMCore", "LstmActorCriticPolicy",
           "LstmActorPolicy", "SegmentedLstmPolicy", "SeqState", "SequenceActorCriticPolicy",
           "SequenceActorPolicy",
           "ThesisTrunk", "TransformerActorCriticPolicy", "TransformerActorPolicy",
           "TransformerCore", "make_core"]
