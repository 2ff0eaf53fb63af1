"""Optuna samplers for ``python train.py --algo A --env ESSGG-v0 -optimize`` (thesis 6.4.4).

The zoo's built-in samplers return ``policy_kwargs`` (net_arch, activation) that replace the
config's wholesale and so drop the ESSGGExtractor, and sample rollout sizes that can exceed
``-n``. These samplers leave ``policy_kwargs`` and every other config value alone and search
what the thesis tuned:

* the step penalty ρ (env kwarg ``step_penalty``), for every algorithm: returned under
  :data:`ENV_KWARGS`, which :class:`sb3_essgg.tuning.TuningExperimentManager` merges into both
  the training and the evaluation env's kwargs;
* for the actor-critic algorithms (a2c, ppo, ppo_lstm, recurrent_a2c) also β_val
  (``vf_coef``) and β_ent (``ent_coef``); REINFORCE has neither (Table 2);
* the learning rate only when asked (``--sample-lr``).

The search space comes from ``additional_args["essgg_search"]`` (a :class:`SearchSpace`; the
default when absent). Param names are the hyperparameter names, so a study's trials show
``step_penalty``, ``vf_coef``, ``ent_coef``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import optuna

#: Key of the sampled env kwargs in a sampler's result (not a model argument).
ENV_KWARGS = "env_kwargs"
#: The thesis's first stage: a coarse log-uniform range for ρ.
COARSE_STEP_PENALTY = (1e-3, 1e-1)
#: The thesis's second stage refines ρ on a grid of this precision.
FINE_STEP = 1e-3


@dataclass(frozen=True)
class SearchSpace:
    """What the samplers search.

    :param step_penalty: ``"coarse"`` (log-uniform over :data:`COARSE_STEP_PENALTY`, stage 1),
        ``"none"`` (ρ stays the config's), or ``(low, high)``: uniform on the 1e-3 grid
        (stage 2, the thesis's refinement precision).
    :param sample_lr: also search the learning rate (log-uniform 3e-5 … 3e-4; Table 8: 1e-4).
    """

    step_penalty: str | tuple[float, float] = "coarse"
    sample_lr: bool = False

    @classmethod
    def parse_step_penalty(cls, text: str) -> str | tuple[float, float]:
        """``"coarse"``, ``"none"`` or ``"LOW:HIGH"`` (multiples of 1e-3, 0 < LOW < HIGH)."""
        if text in ("coarse", "none"):
            return text
        try:
            low, high = (float(x) for x in text.split(":"))
        except ValueError:
            raise ValueError(f"--step-penalty-range {text!r}: expected 'coarse', 'none' or "
                             "'LOW:HIGH' (e.g. 0.005:0.030)") from None
        on_grid = all(math.isclose(x / FINE_STEP, round(x / FINE_STEP), abs_tol=1e-6)
                      for x in (low, high))
        if not (0 < low < high) or not on_grid:
            raise ValueError(f"--step-penalty-range {text!r}: expected 0 < LOW < HIGH, both "
                             f"multiples of {FINE_STEP:g} (the refinement grid)")
        return (low, high)

    def describe(self) -> dict[str, Any]:
        """JSON-able description (a study's protocol)."""
        sp = self.step_penalty
        return {"step_penalty": sp if isinstance(sp, str) else list(sp),
                "sample_lr": self.sample_lr}


def _space(additional_args: dict) -> SearchSpace:
    return additional_args.get("essgg_search") or SearchSpace()


def _sample_common(trial: optuna.Trial, space: SearchSpace) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if space.step_penalty == "coarse":
        rho = trial.suggest_float("step_penalty", *COARSE_STEP_PENALTY, log=True)
        out[ENV_KWARGS] = {"step_penalty": rho}
    elif space.step_penalty != "none":
        low, high = space.step_penalty
        rho = trial.suggest_float("step_penalty", low, high, step=FINE_STEP)
        out[ENV_KWARGS] = {"step_penalty": round(rho, 6)}
    if space.sample_lr:
        out["learning_rate"] = trial.suggest_float("learning_rate", 3e-5, 3e-4, log=True)
    return out


def sample_reinforce(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict
                     ) -> dict[str, Any]:
    """ρ (and with ``sample_lr`` the learning rate): REINFORCE has no β_val / β_ent."""
    return _sample_common(trial, _space(additional_args))


def sample_actor_critic(trial: optuna.Trial, n_actions: int, n_envs: int,
                        additional_args: dict) -> dict[str, Any]:
    """ρ, β_val ∈ [0.25, 2] and β_ent ∈ [1e-3, 0.1] (log) for A2C / PPO / RecurrentPPO /
    RecurrentA2C (Table 2 found 1 and 0.03); keeps the config's policy_kwargs."""
    return {
        **_sample_common(trial, _space(additional_args)),
        "vf_coef": trial.suggest_float("vf_coef", 0.25, 2.0),
        "ent_coef": trial.suggest_float("ent_coef", 1e-3, 0.1, log=True),
    }


def convert_params(params: dict[str, Any]) -> dict[str, Any]:
    """A stored trial's params → hyperparams (``--trial-id`` reloads): ``step_penalty`` goes
    under :data:`ENV_KWARGS`, the rest are model arguments."""
    out = dict(params)
    if "step_penalty" in out:
        out[ENV_KWARGS] = {"step_penalty": out.pop("step_penalty")}
    return out


SAMPLERS: dict[str, Callable[..., dict[str, Any]]] = {
    "a2c": sample_actor_critic, "ppo": sample_actor_critic, "ppo_lstm": sample_actor_critic,
    "recurrent_a2c": sample_actor_critic, "reinforce": sample_reinforce,
}


def register_zoo_samplers() -> None:
    """Install these samplers and converters in the zoo; train.py calls this, so it affects
    only ESSGG training runs."""
    from rl_zoo3 import hyperparams_opt

    for algo, sampler in SAMPLERS.items():
        hyperparams_opt.HYPERPARAMS_SAMPLER[algo] = sampler
        hyperparams_opt.HYPERPARAMS_CONVERTER[algo] = convert_params
