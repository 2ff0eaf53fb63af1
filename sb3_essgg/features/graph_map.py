"""``GraphMapExtractor``: the scene graphs through the HGT extractor and the explorer's memory
map through its CNN, side by side.

For the observation of :class:`~sb3_essgg.envs.explorer_obs.ExplorerObservation` with
``keep_graphs=True``: the env's own keys (``lssg_*``, ``gssg_*``, ``last_action``, ``pose``)
go to an :class:`~sb3_essgg.features.extractor.ESSGGExtractor`, ``map`` and ``scalars`` to a
:class:`~sb3_essgg.features.map_encoder.MapEncoder`; the output is their concatenation,
(B, graph features_dim + map features_dim). The graph branch's acting memo works as in the
graph-only extractor (its encoders are found inside this module).
"""

from __future__ import annotations

from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from sb3_essgg.features.extractor import ESSGGExtractor
from sb3_essgg.features.map_encoder import MapEncoder

MAP_KEYS = ("map", "scalars")


class GraphMapExtractor(BaseFeaturesExtractor):
    """(B, ``graph.features_dim`` + ``grid.features_dim``) from both branches.

    :param observation_space: a Dict with the ``ESSGG-v0`` keys and ``map`` / ``scalars``.
    :param graph_kwargs: :class:`ESSGGExtractor` kwargs (its ``vision`` defaults to ``"none"``).
    :param map_kwargs: :class:`MapEncoder` kwargs.
    """

    def __init__(self, observation_space: spaces.Dict, graph_kwargs: dict[str, Any] | None = None,
                 map_kwargs: dict[str, Any] | None = None) -> None:
        own = dict(getattr(observation_space, "spaces", {}))
        missing = [k for k in (*MAP_KEYS, "gssg_node_features", "pose") if k not in own]
        if missing:
            raise ValueError(f"GraphMapExtractor needs the observation keys {missing}: wrap the "
                             "env in ExplorerObservation(keep_graphs=True); got "
                             f"{sorted(own)}")
        graph = ESSGGExtractor(spaces.Dict({k: v for k, v in own.items() if k not in MAP_KEYS}),
                               **{"vision": "none", **(graph_kwargs or {})})
        grid = MapEncoder(spaces.Dict({k: own[k] for k in MAP_KEYS}), **(map_kwargs or {}))
        super().__init__(observation_space, graph.features_dim + grid.features_dim)
        self.graph, self.grid = graph, grid

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        return torch.cat([self.graph(observations), self.grid(observations)], dim=1)
