"""Policy names of :class:`~sb3_essgg.recurrent_a2c.RecurrentA2C` (its ``policy_aliases``), like
sb3-contrib's ``ppo_recurrent/policies.py``: every name builds what it says."""

from sb3_essgg.policies import (
    FeedForwardActorCriticPolicy,
    LstmActorCriticPolicy,
    SequenceActorCriticPolicy,
    TransformerActorCriticPolicy,
)

#: Any core, chosen by ``policy_kwargs["sequence_model"]`` (default ``"lstm"``).
SequencePolicy = SequenceActorCriticPolicy
MultiInputLstmPolicy = LstmActorCriticPolicy
MultiInputTransformerPolicy = TransformerActorCriticPolicy
#: Feed-forward (no memory), as SB3's ``MultiInputPolicy`` is an MLP over Dict observations.
MultiInputPolicy = FeedForwardActorCriticPolicy
