"""Algorithms for sequence policies: recurrent A2C and REINFORCE, and their rl-zoo registration.

``register_zoo()`` adds them to ``rl_zoo3.ALGOS`` as ``recurrent_a2c`` and ``reinforce``; call
it before the zoo parses ``--algo`` (``train.py``) or loads a checkpoint by algorithm name.
"""

from sb3_essgg.algos.buffers import EpisodeBuffer, SequenceRolloutBuffer, discounted_returns
from sb3_essgg.algos.recurrent_a2c import RecurrentA2C
from sb3_essgg.algos.reinforce import REINFORCE, normalise_returns

#: zoo names → classes.
ZOO_ALGOS = {"recurrent_a2c": RecurrentA2C, "reinforce": REINFORCE}


def register_zoo() -> None:
    """Add ``recurrent_a2c`` and ``reinforce`` to ``rl_zoo3.ALGOS`` (idempotent)."""
    from rl_zoo3 import ALGOS

    ALGOS.update(ZOO_ALGOS)


__all__ = ["REINFORCE", "ZOO_ALGOS", "EpisodeBuffer", "RecurrentA2C", "SequenceRolloutBuffer",
           "discounted_returns", "normalise_returns", "register_zoo"]
