"""rl-zoo hyperparameters for SB3 PPO on ESSGG-v0 (``python train.py --algo ppo --env ESSGG-v0``).

Same encoder, cached vision and env block as ``a2c.py`` (Table 8 lr, γ, clip; Table 2 ρ 0.014);
PPO-specific values are SB3 defaults scaled to 40-step episodes.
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
        "n_steps": 160,
        "batch_size": 64,
        "n_epochs": 4,
        "gae_lambda": 0.95,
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
