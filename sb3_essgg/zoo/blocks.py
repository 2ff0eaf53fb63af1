"""Shared building blocks of the rl-zoo hyperparams files in ``hyperparams/``.

The zoo reads those ``.py`` files itself; they import from here so the common parts (the env
block with the thesis values, the extractor policy kwargs, the vision wrapper and the
callbacks) are written once.
"""

from __future__ import annotations

from typing import Any

from sb3_essgg.features import ESSGGExtractor

#: Env wrapper serving frozen ResNet18 features per pose (``vision="cached"``).
CACHED_VISION = "sb3_essgg.features.vision_cache.CachedVisionWrapper"
#: Callback logging ``info["episode_metrics"]`` as ``essgg/*`` TensorBoard scalars.
METRICS_CALLBACK = "sb3_essgg.callbacks.EpisodeMetricsCallback"
#: Callback turning the extractor's acting memo on for each rollout of SB3's algorithms
#: (this project's algorithms turn it on themselves).
ACTING_MEMO_CALLBACK = "sb3_essgg.callbacks.ActingMemoCallback"
#: The ``"callback"`` list of the SB3-algorithm configs; the memo's first: rl-zoo calls the
#: first callback's ``on_training_end`` however training ends, which closes the memo.
SB3_CALLBACKS = [ACTING_MEMO_CALLBACK, METRICS_CALLBACK]
#: Per-episode metrics the zoo's Monitor writes beside reward and length (``monitor.csv``,
#: the zoo's plots, SB3's ``ep_info_buffer``): the env puts them in every step's info.
MONITOR_KWARGS = {"info_keywords": ("node_recall", "edge_recall", "steps", "path_length",
                                    "move_success_rate")}
#: Thesis Table 8 values shared by every algorithm.
TABLE_8 = {"learning_rate": 1e-4, "gamma": 0.99, "max_grad_norm": 0.5}


def env_kwargs(step_penalty: float = 0.014, **overrides: Any) -> dict[str, Any]:
    """ESSGG-v0 kwargs: train kitchens, ρ (Table 2), the thesis's visibility parameters and
    visibility rule, no per-step render (vision comes cached or not at all). ``visibility`` is
    written out, not left to the env's default, so that it is part of every settings hash and
    saved config."""
    return {"scenes": "train", "step_penalty": step_penalty, "visibility": "thesis",
            "visibility_update": "every_step", "observe_rgb": False, **overrides}


def policy_kwargs(vision: str = "cached", graph_hidden: int = 256, width: int = 512,
                  **extra: Any) -> dict[str, Any]:
    """Policy kwargs with the ESSGGExtractor and a ``[width, width]`` actor and critic."""
    return {"features_extractor_class": ESSGGExtractor,
            "features_extractor_kwargs": {"vision": vision, "graph_hidden": graph_hidden},
            "net_arch": {"pi": [width, width], "vf": [width, width]}, **extra}
