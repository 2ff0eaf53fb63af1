"""Policy names of :class:`~sb3_essgg.reinforce.REINFORCE` (its ``policy_aliases``): actor-only
policies (REINFORCE has no critic); every name builds what it says."""

from sb3_essgg.policies import (
    FeedForwardActorPolicy,
    LstmActorPolicy,
    SequenceActorPolicy,
    TransformerActorPolicy,
)

#: Any core, chosen by ``policy_kwargs["sequence_model"]`` (default ``"lstm"``).
SequencePolicy = SequenceActorPolicy
MultiInputLstmPolicy = LstmActorPolicy
MultiInputTransformerPolicy = TransformerActorPolicy
#: Feed-forward (no memory), as SB3's ``MultiInputPolicy`` is an MLP over Dict observations.
MultiInputPolicy = FeedForwardActorPolicy
