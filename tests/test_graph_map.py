"""The graph + map input: ExplorerObservation keeping the graphs, GraphMapExtractor, and the
graph extractor with the agent's scalars only."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3.common.preprocessing import preprocess_obs

from sb3_essgg.envs.essgg_env import ESSGGEnv
from sb3_essgg.envs.explorer_obs import SCALARS, ExplorerObservation
from sb3_essgg.features.extractor import ESSGGExtractor
from sb3_essgg.features.graph_map import GraphMapExtractor
from sb3_essgg.zoo.graph_explorer import graph_explorer_hyperparams

ACTIONS = [(1, 0), (0, 1), (1, 0), (2, 0), (0, 2), (3, 0)]


def _play(keep_graphs: bool, actions: list[tuple[int, int]] = ACTIONS,
          **wrapper: int) -> tuple[ExplorerObservation, list[dict]]:
    env = ExplorerObservation(ESSGGEnv(scenes="FloorPlan2", observe_rgb=False),
                              keep_graphs=keep_graphs, **wrapper)
    obs, _ = env.reset(seed=3)
    out = [obs]
    for a in actions:
        obs, *_ = env.step(np.array(a))
        out.append(obs)
    return env, out


def _batch(env: ExplorerObservation, obs: list[dict]) -> dict[str, torch.Tensor]:
    space = env.observation_space
    return preprocess_obs({k: torch.as_tensor(np.stack([np.asarray(o[k]) for o in obs]))
                           for k in space.spaces}, space)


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
    batch = _batch(env, obs)
    ext = GraphMapExtractor(env.observation_space,
                            graph_kwargs={"graph_hidden": 16, "node_frame": "egocentric"},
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


def test_graph_extractor_appends_the_scalars_and_nothing_of_the_map():
    env, obs = _play(True, [(1, 0)] * 7 + [(0, 1)], radius=1, view_depth=0)  # 7th move blocked
    batch = _batch(env, obs)
    kwargs = dict(vision="none", graph_hidden=8, graph_layers=1, node_frame="egocentric",
                  graphs=("gssg",))
    plain = ESSGGExtractor(env.observation_space, **kwargs)
    ext = ESSGGExtractor(env.observation_space, **kwargs, scalars=True)
    ext.load_state_dict(plain.state_dict())  # no weights of its own: the same state dict
    k = env.observation_space["scalars"].shape[0]
    assert ext.features_dim == plain.features_dim + k
    with torch.no_grad():
        out = ext(batch)
        torch.testing.assert_close(out[:, :plain.features_dim], plain(batch))
        torch.testing.assert_close(out[:, plain.features_dim:], batch["scalars"])
        batch["map"] = torch.rand_like(batch["map"])  # the map is not read
        torch.testing.assert_close(ext(batch), out)
    move_ok = SCALARS.index("move_ok")
    assert set(out[:, plain.features_dim + move_ok].tolist()) == {0.0, 1.0}  # a move failed
    with pytest.raises(ValueError, match=r"scalars=True needs the 'scalars' observation"):
        ESSGGExtractor(ESSGGEnv(scenes="FloorPlan2", observe_rgb=False).observation_space,
                       **kwargs, scalars=True)


def test_scalars_block_wraps_the_env_and_excludes_the_map_explorer():
    block = graph_explorer_hyperparams(graphs=("gssg",), with_scalars=True)
    wrapper = block["env_wrapper"][0]["sb3_essgg.envs.explorer_obs.ExplorerObservation"]
    assert wrapper == {"radius": 1, "view_depth": 0, "keep_graphs": True}
    assert block["policy_kwargs"]["features_extractor_kwargs"]["scalars"] is True
    with pytest.raises(ValueError, match="with_scalars is for the graph-only extractor"):
        graph_explorer_hyperparams(with_map=True, with_scalars=True)


def test_free_space_reaches_the_graph_agents_through_their_scalars_or_map():
    scalars = graph_explorer_hyperparams(graphs=("gssg",), with_scalars=True, free_space=True)
    (obs_wrapper,) = [w for w in scalars["env_wrapper"] if isinstance(w, dict)
                      and any("ExplorerObservation" in k for k in w)]
    kwargs = next(iter(obs_wrapper.values()))
    assert kwargs["free_space"] is True and kwargs["view_depth"] == 6
    plain = graph_explorer_hyperparams(graphs=("gssg",), with_scalars=True)
    assert "free_space" not in repr(plain)  # off: the block of before
    with pytest.raises(ValueError, match="free_space=True needs with_map or with_scalars"):
        graph_explorer_hyperparams(free_space=True)
