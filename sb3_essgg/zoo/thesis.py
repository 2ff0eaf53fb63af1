"""The four agents of the thesis's ablation (6.5) as rl-zoo hyperparameter blocks.

Table 8 (shared): Adam lr 1e-4, γ 0.99, n-step 40, gradient clip 0.5, 40-step episodes, LSTM
2 × 512, Transformer 2 layers / d_model 512 / 4 heads / feed-forward 512 / dropout 0.1, MLP 512.
Table 2 (per agent): step penalty ρ; A2C β_val 1, β_ent 0.03; REINFORCE has no critic and no
entropy term. The training protocol (7.2) is 1000 macro-episodes of one episode per training
kitchen, single worker: ``scene_sampling="cycle"``, ``n_envs=1``, ≈ 266k steps.

Choices the thesis leaves open: REINFORCE updates on ``n_episodes=10`` (one macro-episode,
N in eq. 8); the ResNet18 is frozen and its features cached per pose (``vision="cached"``, as
in ``hyperparams/a2c.py``) instead of fine-tuned — see :func:`thesis_hyperparams`.
"""

from __future__ import annotations

import copy
from typing import Any

from sb3_essgg.zoo.blocks import (
    CACHED_VISION,
    METRICS_CALLBACK,
    MONITOR_KWARGS,
    TABLE_8,
    env_kwargs,
)

#: Table 2: step penalty ρ per (algorithm, sequence model).
STEP_PENALTY = {("recurrent_a2c", "lstm"): 0.014, ("recurrent_a2c", "transformer"): 0.013,
                ("reinforce", "lstm"): 0.071, ("reinforce", "transformer"): 0.037}
#: 1000 macro-episodes × 10 kitchens × ≈ 26.6 steps (thesis 7.2, episodes calibrated to ≈ 25).
THESIS_TIMESTEPS = 266_000


def thesis_hyperparams(algo: str, sequence_model: str, vision: str = "cached"
                       ) -> dict[str, Any]:
    """The zoo block for ``ESSGG-v0`` of one thesis agent.

    Args:
        algo: ``"recurrent_a2c"`` or ``"reinforce"``.
        sequence_model: ``"lstm"`` or ``"transformer"``.
        vision: ``"cached"`` (frozen ResNet18 features looked up per pose via
            ``CachedVisionWrapper``, like ``hyperparams/a2c.py``), ``"none"`` (graphs + last
            action only) or ``"finetune"`` (the thesis: ResNet18 trained end to end on the
            224×224 renders; slow on a CPU).
    """
    if (algo, sequence_model) not in STEP_PENALTY:
        raise ValueError(f"no thesis agent {algo!r} × {sequence_model!r}: expected one of "
                         f"{sorted(STEP_PENALTY)}")
    block: dict[str, Any] = {
        "policy": "SequencePolicy",
        "n_timesteps": THESIS_TIMESTEPS,
        "n_envs": 1,
        **TABLE_8,
        "policy_kwargs": {
            "sequence_model": sequence_model,
            "hidden_dim": 512, "n_layers": 2, "n_heads": 4, "ff_dim": 512, "dropout": 0.1,
            "context_window": 40,
            "trunk_arch": [512, 512],
            # REINFORCE has no critic: its actor-only policy takes only the policy head.
            "net_arch": {"pi": [512], "vf": [512]} if algo == "recurrent_a2c" else {"pi": [512]},
            "features_extractor_kwargs": {"vision": vision},
        },
        "env_kwargs": env_kwargs(STEP_PENALTY[(algo, sequence_model)], max_steps=40,
                                 scene_sampling="cycle", observe_rgb=vision == "finetune"),
        "callback": METRICS_CALLBACK,
        "monitor_kwargs": MONITOR_KWARGS,
    }
    if vision == "cached":
        block["env_wrapper"] = CACHED_VISION
    if algo == "recurrent_a2c":
        block.update(n_steps=40, gae_lambda=1.0, vf_coef=1.0, ent_coef=0.03)
    else:
        block.update(n_episodes=10, ent_coef=0.0)
    return copy.deepcopy(block)
