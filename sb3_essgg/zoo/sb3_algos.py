"""SB3's own algorithms (A2C, PPO, sb3-contrib RecurrentPPO) on ``ESSGG-v0``'s padded graphs
through the :class:`~sb3_essgg.features.ESSGGExtractor`, as rl-zoo hyperparameter blocks.

Thesis values where they apply: Table 8 (lr 1e-4, γ 0.99, gradient clip 0.5) and Table 2 for
A2C-LSTM (ρ 0.014, β_val 1, β_ent 0.03); PPO's own values are SB3 defaults scaled to 40-step
episodes. The registry (:mod:`sb3_essgg.zoo.registry`) names the variants.
"""

from __future__ import annotations

from typing import Any

from sb3_essgg.zoo.blocks import (
    CACHED_VISION,
    MONITOR_KWARGS,
    SB3_CALLBACKS,
    TABLE_8,
    env_kwargs,
    policy_kwargs,
)
from sb3_essgg.zoo.explorer import THESIS_STEP_PENALTY, reward_terms

#: Per algorithm: the zoo policy and the values that differ between the three.
_ALGO_VALUES: dict[str, dict[str, Any]] = {
    "a2c": {"policy": "MultiInputPolicy", "n_steps": 10, "gae_lambda": 1.0},
    "ppo": {"policy": "MultiInputPolicy", "n_steps": 160, "batch_size": 64, "n_epochs": 4,
            "gae_lambda": 0.95},
    "ppo_lstm": {"policy": "MultiInputLstmPolicy", "n_steps": 160, "batch_size": 160,
                 "n_epochs": 4, "gae_lambda": 0.95},
}


def sb3_hyperparams(algo: str, vision: str = "none", graph_hidden: int = 256, width: int = 512,
                    n_timesteps: int = 100_000, reward: str = "thesis",
                    rho: float = THESIS_STEP_PENALTY) -> dict[str, Any]:
    """The zoo block for ``ESSGG-v0`` of SB3 ``algo`` (``"a2c"``, ``"ppo"``, ``"ppo_lstm"``).

    Args:
        vision: the extractor's image stream: ``"none"`` (graphs + last action), ``"cached"``
            (frozen ResNet18 features per pose through ``CachedVisionWrapper``; the first run
            renders and encodes every pose of the kitchens) or ``"finetune"`` (224×224 renders,
            ResNet18 trained end to end; slow on a CPU).
        graph_hidden / width: HGT width and the ``[width, width]`` actor and critic.
        n_timesteps: the zoo's default training length (``-n`` replaces it).
        reward / rho: ``"thesis"``: the env's reward (eq. 17–19) with step penalty ρ (Table 2:
            0.014); ``"recall"``: the explorers' recall reward (ΔNode Recall + 0.1·Δ mean V − ρ,
            :class:`~sb3_essgg.envs.explorer_reward.RecallReward`) with this ρ, the env's step
            penalty then unused (kept at 0.014).
    """
    step_penalty, reward_wrappers = reward_terms(reward, rho)
    if algo not in _ALGO_VALUES:
        raise ValueError(f"algo={algo!r}: expected one of {sorted(_ALGO_VALUES)}")
    extra = {"lstm_hidden_size": width, "n_lstm_layers": 2} if algo == "ppo_lstm" else {}
    block: dict[str, Any] = {
        **_ALGO_VALUES[algo],
        "n_timesteps": n_timesteps,
        "n_envs": 4,
        "vf_coef": 1.0,
        "ent_coef": 0.03,
        **TABLE_8,
        "policy_kwargs": policy_kwargs(vision, graph_hidden=graph_hidden, width=width, **extra),
        "env_kwargs": env_kwargs(step_penalty=step_penalty, observe_rgb=vision == "finetune"),
        "callback": SB3_CALLBACKS,  # the acting memo opens per rollout
        "monitor_kwargs": MONITOR_KWARGS,
    }
    wrappers: list[Any] = [*([CACHED_VISION] if vision == "cached" else []), *reward_wrappers]
    if wrappers:  # the zoo takes one wrapper as itself or several as a list
        block["env_wrapper"] = wrappers[0] if len(wrappers) == 1 else wrappers
    return block
