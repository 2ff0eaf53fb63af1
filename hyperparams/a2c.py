"""rl-zoo hyperparameters for SB3 A2C on ESSGG-v0 (``python train.py --algo a2c --env ESSGG-v0``).

Thesis values where they apply: Table 8 (lr 1e-4, γ 0.99, gradient clip 0.5, 40-step episodes,
n-step 40 → here n_steps × n_envs) and Table 2 for A2C-LSTM (ρ 0.014, β_val 1, β_ent 0.03).
A ``.py`` file because the zoo ``eval()``s string policy_kwargs in its own module; real classes
are passed here. Switch scenes / ρ / visibility mode / vision on the command line with
``--env-kwargs`` (it replaces the whole env_kwargs block, so repeat what you keep) and
``--hyperparams policy_kwargs:"dict(...)"`` is not needed: edit a copy of this file and pass it
with ``--conf-file``.
"""

from sb3_essgg.features import ESSGGExtractor

hyperparams = {
    "ESSGG-v0": {
        "policy": "MultiInputPolicy",
        "n_timesteps": 100_000,
        "n_envs": 4,
        "n_steps": 10,
        "learning_rate": 1e-4,
        "gamma": 0.99,
        "gae_lambda": 1.0,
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
