"""All rl-zoo glue: the shared hyperparams blocks (:mod:`~sb3_essgg.zoo.blocks`), the four
thesis agents (:mod:`~sb3_essgg.zoo.thesis`), SB3's algorithms on the graphs
(:mod:`~sb3_essgg.zoo.sb3_algos`), the explorers (:mod:`~sb3_essgg.zoo.explorer`), the registry
naming them all (:mod:`~sb3_essgg.zoo.registry`; ``hyperparams/*.py`` look entries up there),
Optuna samplers (:mod:`~sb3_essgg.zoo.samplers`), registration
(:mod:`~sb3_essgg.zoo.registration`) and the ``train.py`` / ``enjoy.py`` command lines
(:mod:`~sb3_essgg.zoo.cli`).
"""

from sb3_essgg.zoo.blocks import (
    ACTING_MEMO_CALLBACK,
    CACHED_VISION,
    METRICS_CALLBACK,
    MONITOR_KWARGS,
    SB3_CALLBACKS,
    TABLE_8,
    env_kwargs,
    policy_kwargs,
)
from sb3_essgg.zoo.registration import ZOO_ALGOS, register_zoo
from sb3_essgg.zoo.thesis import STEP_PENALTY, THESIS_TIMESTEPS, thesis_hyperparams

__all__ = ["ACTING_MEMO_CALLBACK", "CACHED_VISION", "METRICS_CALLBACK", "MONITOR_KWARGS",
           "SB3_CALLBACKS", "STEP_PENALTY", "TABLE_8", "THESIS_TIMESTEPS", "ZOO_ALGOS",
           "env_kwargs", "policy_kwargs", "register_zoo", "thesis_hyperparams"]
