"""Experiments over agents, seeds and baselines, and their statistics (:mod:`.stats`)."""

from sb3_essgg.experiments.stats import BootstrapResult, bootstrap_diff, verdict

__all__ = ["BootstrapResult", "bootstrap_diff", "verdict"]
