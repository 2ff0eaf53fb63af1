"""Registering this project's algorithms and Optuna samplers with rl-zoo3.

Call :func:`register_zoo` before the zoo parses ``--algo`` (``train.py``, ``enjoy.py``) or loads
a checkpoint by algorithm name; it is idempotent.
"""

from __future__ import annotations

from typing import Any

from sb3_essgg.dagger_ppo import DAggerPPO
from sb3_essgg.recurrent_a2c import RecurrentA2C
from sb3_essgg.reinforce import REINFORCE

#: zoo names → classes.
ZOO_ALGOS: dict[str, Any] = {"recurrent_a2c": RecurrentA2C, "reinforce": REINFORCE,
                             "dagger_ppo": DAggerPPO}


def register_zoo(samplers: bool = True) -> None:
    """Add ``recurrent_a2c``, ``reinforce`` and ``dagger_ppo`` to ``rl_zoo3.ALGOS`` and
    (``samplers``) install this project's Optuna samplers (:mod:`sb3_essgg.zoo.samplers`)."""
    from rl_zoo3 import ALGOS

    ALGOS.update(ZOO_ALGOS)
    if samplers:
        from sb3_essgg.zoo.samplers import register_zoo_samplers

        register_zoo_samplers()
