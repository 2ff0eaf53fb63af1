"""Optuna samplers for ``python train.py --algo a2c|ppo --env ESSGG-v0 -optimize``.

The zoo's built-in samplers return ``policy_kwargs`` (net_arch, activation) that replace the
config's wholesale and so drop the ESSGGExtractor. These samplers leave ``policy_kwargs`` alone
and search what the thesis tuned for A2C (6.4.4: the value and entropy coefficients β_val,
β_ent) plus the learning rate around Table 8's 1e-4. (The step penalty ρ is an env argument the
zoo's sampler cannot reach: pass it with ``--env-kwargs``.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import optuna


def sample_a2c(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict
               ) -> dict[str, Any]:
    """β_val, β_ent and lr for (SB3 or recurrent) A2C; keeps the config's policy_kwargs."""
    return {
        "vf_coef": trial.suggest_float("vf_coef", 0.25, 1.0),
        "ent_coef": trial.suggest_float("ent_coef", 1e-3, 0.1, log=True),
        "learning_rate": trial.suggest_float("learning_rate", 3e-5, 3e-4, log=True),
    }


def sample_ppo(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict
               ) -> dict[str, Any]:
    """As :func:`sample_a2c` plus PPO's clip range."""
    return {**sample_a2c(trial, n_actions, n_envs, additional_args),
            "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3])}


SAMPLERS: dict[str, Callable[..., dict[str, Any]]] = {"a2c": sample_a2c, "ppo": sample_ppo}


def register_zoo_samplers() -> None:
    """Install these samplers (and identity converters for ``--trial-id`` reloads) in the zoo;
    train.py calls this, so it affects only ESSGG training runs."""
    from rl_zoo3 import hyperparams_opt

    for algo, sampler in SAMPLERS.items():
        hyperparams_opt.HYPERPARAMS_SAMPLER[algo] = sampler
        hyperparams_opt.HYPERPARAMS_CONVERTER[algo] = dict
