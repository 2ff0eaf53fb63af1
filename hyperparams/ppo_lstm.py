"""rl-zoo hyperparameters for sb3-contrib RecurrentPPO on ESSGG-v0
(``python train.py --algo ppo_lstm --env ESSGG-v0``): ``MultiInputLstmPolicy`` over the
ESSGGExtractor features, a 2-layer LSTM of 512 (thesis Table 8), lr 1e-4, γ 0.99, clip 0.5,
ρ 0.014 (Table 2, A2C-LSTM), cached frozen vision as in ``a2c.py``.
"""

from sb3_essgg.features import ESSGGExtractor

hyperparams = {
    "ESSGG-v0": {
        "policy": "MultiInputLstmPolicy",
        "n_timesteps": 100_000,
        "n_envs": 4,
        "n_steps": 160,
        "batch_size": 160,
        "n_epochs": 4,
        "learning_rate": 1e-4,
        "gamma": 0.99,
        "gae_lambda": 0.95,
        "vf_coef": 1.0,
        "ent_coef": 0.03,
        "max_grad_norm": 0.5,
        "policy_kwargs": {
            "features_extractor_class": ESSGGExtractor,
            "features_extractor_kwargs": {"vision": "cached"},
            "lstm_hidden_size": 512,
            "n_lstm_layers": 2,
            "net_arch": {"pi": [512, 512], "vf": [512, 512]},
        },
        "env_kwargs": {
            "scenes": "train",
            "step_penalty": 0.014,
            "visibility_update": "every_step",
            "observe_rgb": False,
        },
        "env_wrapper": "sb3_essgg.features.vision_cache.CachedVisionWrapper",
        "callback": "sb3_essgg.callbacks.EpisodeMetricsCallback",
    }
}
