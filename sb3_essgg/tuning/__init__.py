"""Hyperparameter search for ESSGG agents through rl-zoo3's Optuna integration."""

from sb3_essgg.tuning.samplers import SAMPLERS, register_zoo_samplers

__all__ = ["SAMPLERS", "register_zoo_samplers"]
