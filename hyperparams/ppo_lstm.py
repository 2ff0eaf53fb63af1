"""rl-zoo hyperparameters for sb3-contrib RecurrentPPO on ESSGG-v0
(``python train.py --algo ppo_lstm --env ESSGG-v0``): ``MultiInputLstmPolicy`` over the
ESSGGExtractor features with a 2-layer LSTM of 512 (Table 8), lr 1e-4, γ 0.99, clip 0.5,
ρ 0.014 (Table 2, A2C-LSTM), cached frozen vision as in ``a2c.py``.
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
        "policy": "MultiInputLstmPolicy",
        "n_timesteps": 100_000,
        "n_envs": 4,
        "n_steps": 160,
        "batch_size": 160,
        "n_epochs": 4,
        "gae_lambda": 0.95,
        "vf_coef": 1.0,
        "ent_coef": 0.03,
        **TABLE_8,
        "policy_kwargs": policy_kwargs("cached", lstm_hidden_size=512, n_lstm_layers=2),
        "env_kwargs": env_kwargs(step_penalty=0.014),
        "env_wrapper": CACHED_VISION,
        "callback": SB3_CALLBACKS,
        "monitor_kwargs": MONITOR_KWARGS,
    }
}
