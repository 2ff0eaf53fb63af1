"""The graph + map input: ExplorerObservation keeping the graphs, and GraphMapExtractor."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3.common.preprocessing import preprocess_obs

from sb3_essgg.envs.essgg_env import ESSGGEnv
from sb3_essgg.envs.explorer_obs import ExplorerObservation
from sb3_essgg.features.graph_map import GraphMapExtractor

ACTIONS = [(1, 0), (0, 1), (1, 0), (2, 0), (0, 2), (3, 0)]


def _play(keep_graphs: bool) -> tuple[ExplorerObservation, list[dict]]:
    env = ExplorerObservation(ESSGGEnv(scenes="FloorPlan2", observe_rgb=False),
                              keep_graphs=keep_graphs)
    obs, _ = env.reset(seed=3)
    out = [obs]
    for a in ACTIONS:
        obs, *_ = env.step(np.array(a))
        out.append(obs)
    return env, out


def test_kept_graphs_sit_beside_an_unchanged_map():
    plain_env, plain = _play(False)
    both_env, both = _play(True)
    assert set(plain_env.observation_space.spaces) == {"map", "scalars"}
    assert {"map", "scalars", "gssg_node_features", "lssg_edge_index", "pose",
            "last_action"} <= set(both_env.observation_space.spaces)
    for a, b in zip(plain, both, strict=True):
        np.testing.assert_array_equal(a["map"], b["map"])
        np.testing.assert_array_equal(a["scalars"], b["scalars"])
        assert both_env.observation_space.contains(b)
    inner = ESSGGEnv(scenes="FloorPlan2", observe_rgb=False)
    raw, _ = inner.reset(seed=3)
    np.testing.assert_array_equal(raw["gssg_node_features"], both[0]["gssg_node_features"])


def test_graph_map_extractor_concatenates_both_branches():
    env, obs = _play(True)
    space = env.observation_space
    batch = preprocess_obs({k: torch.as_tensor(np.stack([np.asarray(o[k]) for o in obs]))
                            for k in space.spaces}, space)
    ext = GraphMapExtractor(space, graph_kwargs={"graph_hidden": 16, "node_frame": "egocentric"},
                            map_kwargs={"map_dim": 32, "scalar_dim": 8})
    assert ext.features_dim == (32 + 4 * 16) + (32 + 8)
    with torch.no_grad():
        out = ext(batch)
        assert out.shape == (len(obs), ext.features_dim)
        torch.testing.assert_close(out[:, :ext.graph.features_dim], ext.graph(batch))
        torch.testing.assert_close(out[:, ext.graph.features_dim:], ext.grid(batch))
    with pytest.raises(ValueError, match=r"keep_graphs=True"):
        GraphMapExtractor(ExplorerObservation(ESSGGEnv(scenes="FloorPlan2",
                                                       observe_rgb=False)).observation_space)
