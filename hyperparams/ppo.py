"""rl-zoo hyperparameters for SB3 PPO on ESSGG-v0 (``python train.py --algo ppo --env ESSGG-v0``).

Same encoder and environment block as ``a2c.py`` (Table 8 lr, γ, clip; Table 2 ρ 0.014);
PPO-specific values are SB3 defaults scaled to 40-step episodes.
"""

from sb3_essgg.features import ESSGGExtractor

hyperparams = {
    "ESSGG-v0": {
        "policy": "MultiInputPolicy",
        "n_timesteps": 100_000,
        "n_envs": 4,
        "n_steps": 160,
        "batch_size": 64,
        "n_epochs": 4,
        "learning_rate": 1e-4,
        "gamma": 0.99,
        "gae_lambda": 0.95,
        "vf_coef": 1.0,
        "ent_coef": 0.03,
        "max_grad_norm": 0.5,
        "policy_kwargs": {
            "features_extractor_class": ESSGGExtractor,
            # Frozen ResNet18 features served per pose by the wrapper below (thesis 6.2.1 with
            # the backbone fixed): vision="none" + no wrapper is the graph-only variant, and
            # vision="finetune" + observe_rgb=True the thesis's end-to-end setting.
            "features_extractor_kwargs": {"vision": "cached"},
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
