"""rl-zoo hyperparameters for SB3 A2C on ESSGG-v0 (``python train.py --algo a2c --env ESSGG-v0``).

Thesis values: Table 8 (lr 1e-4, γ 0.99, gradient clip 0.5) and Table 2 for A2C-LSTM (ρ 0.014,
β_val 1, β_ent 0.03); plain n-step returns (gae_lambda 1). Frozen ResNet18 features come cached
per pose (``vision="cached"`` + CachedVisionWrapper); ``sb3_essgg.zoo.policy_kwargs("none")``
without the wrapper is the graph-only variant, ``"finetune"`` with ``observe_rgb=True`` the
thesis's end-to-end one. A ``.py`` file because the zoo ``eval()``s string policy_kwargs.
"""

from sb3_essgg.zoo import (
    CACHED_VISION,
    MONITOR_KWARGS,
    SB3_CALLBACKS,
    TABLE_8,
    env_kwargs,
    policy_kwargs,
)

hyperparams = {
    "ESSGG-v0": {
        "policy": "MultiInputPolicy",
        "n_timesteps": 100_000,
        "n_envs": 4,
        "n_steps": 10,
        "gae_lambda": 1.0,
        "vf_coef": 1.0,
        "ent_coef": 0.03,
        **TABLE_8,
        "policy_kwargs": policy_kwargs("cached"),
        "env_kwargs": env_kwargs(step_penalty=0.014),
        "env_wrapper": CACHED_VISION,
        "callback": SB3_CALLBACKS,
        "monitor_kwargs": MONITOR_KWARGS,
    }
}
