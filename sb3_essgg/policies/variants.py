"""Policies that fix the sequence model, behind the zoo names ``MultiInputLstmPolicy``,
``MultiInputTransformerPolicy`` and ``MultiInputPolicy`` (feed-forward, as SB3 uses that name)
of each algorithm's ``policies.py``. Passing another ``sequence_model`` is an error; the generic
:class:`~sb3_essgg.policies.SequenceActorCriticPolicy` / :class:`SequenceActorPolicy` take any.

Arguments as :class:`~sb3_essgg.policies.SequenceActorCriticPolicy`.
"""

from __future__ import annotations

from typing import ClassVar

from sb3_essgg.policies.policy import SequenceActorCriticPolicy, SequenceActorPolicy


class LstmActorCriticPolicy(SequenceActorCriticPolicy):
    """:class:`SequenceActorCriticPolicy` with the LSTM core."""

    fixed_sequence_model: ClassVar[str | None] = "lstm"


class TransformerActorCriticPolicy(SequenceActorCriticPolicy):
    """:class:`SequenceActorCriticPolicy` with the causal Transformer core."""

    fixed_sequence_model: ClassVar[str | None] = "transformer"


class FeedForwardActorCriticPolicy(SequenceActorCriticPolicy):
    """:class:`SequenceActorCriticPolicy` without memory (``sequence_model="none"``)."""

    fixed_sequence_model: ClassVar[str | None] = "none"


class LstmActorPolicy(SequenceActorPolicy):
    """Actor-only :class:`SequenceActorPolicy` with the LSTM core."""

    fixed_sequence_model: ClassVar[str | None] = "lstm"


class TransformerActorPolicy(SequenceActorPolicy):
    """Actor-only :class:`SequenceActorPolicy` with the causal Transformer core."""

    fixed_sequence_model: ClassVar[str | None] = "transformer"


class FeedForwardActorPolicy(SequenceActorPolicy):
    """Actor-only :class:`SequenceActorPolicy` without memory (``sequence_model="none"``)."""

    fixed_sequence_model: ClassVar[str | None] = "none"
