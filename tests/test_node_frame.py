"""Egocentric node features: geometry, invariance under moving the whole scene, the extractor
option and the encoder-file check."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3.common.preprocessing import preprocess_obs

import sb3_essgg  # noqa: F401
from sb3_essgg.features import ESSGGExtractor
from sb3_essgg.features.encoder_file import load_pretrained_encoder, save_encoder
from sb3_essgg.features.node_frame import (
    EGOCENTRIC_FEATURES,
    egocentric_node_features,
    node_feature_count,
)


def _pose(x: float, z: float, heading_deg: float) -> torch.Tensor:
    rad = math.radians(heading_deg)
    return torch.tensor([[x, z, math.sin(rad), math.cos(rad)]])


def _column(feats: torch.Tensor, name: str) -> torch.Tensor:
    return feats[..., EGOCENTRIC_FEATURES.index(name)]


def test_ahead_right_distance_bearing_and_underseen():
    # objects at (x, y, z, V): ahead of, right of, behind and on the agent (facing +z at 0, 0)
    nodes = torch.tensor([[[0.0, 0.9, 2.0, 0.4], [1.5, 0.1, 0.0, 0.9], [0.0, 0.0, -3.0, 0.8],
                           [0.0, 0.5, 0.0, 0.0]]])
    f = egocentric_node_features(nodes, _pose(0.0, 0.0, 0.0))
    assert f.shape == (1, 4, 8)
    torch.testing.assert_close(_column(f, "ahead")[0], torch.tensor([2.0, 0.0, -3.0, 0.0]))
    torch.testing.assert_close(_column(f, "right")[0], torch.tensor([0.0, 1.5, 0.0, 0.0]))
    torch.testing.assert_close(_column(f, "distance")[0], torch.tensor([2.0, 1.5, 3.0, 0.0]))
    torch.testing.assert_close(_column(f, "sin_bearing")[0], torch.tensor([0.0, 1.0, 0.0, 0.0]))
    torch.testing.assert_close(_column(f, "cos_bearing")[0], torch.tensor([1.0, 0.0, -1.0, 1.0]))
    torch.testing.assert_close(_column(f, "height")[0], torch.tensor([0.9, 0.1, 0.0, 0.5]))
    torch.testing.assert_close(_column(f, "underseen")[0], torch.tensor([0.5, 0.0, 0.0, 1.0]))
    # facing +x from (1, 1): +x is ahead and −z is on the right
    g = egocentric_node_features(torch.tensor([[[3.0, 0.0, 1.0, 1.0], [1.0, 0.0, 0.0, 1.0]]]),
                                 _pose(1.0, 1.0, 90.0))
    torch.testing.assert_close(_column(g, "ahead")[0], torch.tensor([2.0, 0.0]), atol=1e-6,
                               rtol=0)
    torch.testing.assert_close(_column(g, "right")[0], torch.tensor([0.0, 1.0]), atol=1e-6,
                               rtol=0)


def _move(x: torch.Tensor, z: torch.Tensor, turn: float) -> tuple[torch.Tensor, torch.Tensor]:
    """(x, z) turned by ``turn`` rad about the y axis, then shifted by (1.25, −3) m."""
    c, s = math.cos(turn), math.sin(turn)
    return c * x + s * z + 1.25, -s * x + c * z - 3.0


def test_moving_scene_and_agent_together_changes_nothing():
    rng = np.random.default_rng(0)
    nodes = torch.tensor(rng.uniform(-4, 4, (3, 20, 4)), dtype=torch.float32)
    nodes[..., 3] = torch.rand(3, 20)
    pose = torch.tensor([[0.5, -1.0, 0.0, 1.0], [2.0, 2.0, 1.0, 0.0], [-1.0, 0.25, 0.0, -1.0]])
    base = egocentric_node_features(nodes, pose)
    for turn in (0.7, 2.0, -1.3):  # rotate the world about the y axis and shift it
        moved = nodes.clone()
        moved[..., 0], moved[..., 2] = _move(nodes[..., 0], nodes[..., 2], turn)
        px, pz = _move(pose[:, 0], pose[:, 1], turn)
        heading = torch.atan2(pose[:, 2], pose[:, 3]) + turn  # the heading turns with the world
        moved_pose = torch.stack([px, pz, torch.sin(heading), torch.cos(heading)], 1)
        torch.testing.assert_close(egocentric_node_features(moved, moved_pose), base,
                                   atol=1e-4, rtol=0)


def test_bad_shapes_and_frames_are_refused():
    with pytest.raises(ValueError, match="node_frame='polar'"):
        node_feature_count("polar")
    with pytest.raises(ValueError, match=r"expected node_features \(B, N, 4\)"):
        egocentric_node_features(torch.zeros(1, 3, 8), torch.zeros(1, 4))


def _batch(env: gym.Env, obs: dict) -> dict[str, torch.Tensor]:
    return preprocess_obs({k: torch.as_tensor(np.asarray(v))[None] for k, v in obs.items()},
                          env.observation_space)


def test_extractor_reads_the_pose_only_in_the_egocentric_frame(tmp_path):
    env = gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False)
    obs, _ = env.reset(seed=0)
    space = env.observation_space
    torch.manual_seed(0)
    world = ESSGGExtractor(space, vision="none", graph_hidden=32)
    torch.manual_seed(0)
    ego = ESSGGExtractor(space, vision="none", graph_hidden=32, node_frame="egocentric")
    assert ego.features_dim == world.features_dim
    assert ego.gssg.feature_proj.in_features == len(EGOCENTRIC_FEATURES)
    moved = dict(obs, pose=obs["pose"] + np.float32([0.5, -0.25, 0.0, 0.0]))
    with torch.no_grad():
        w0, w1 = world(_batch(env, obs)), world(_batch(env, moved))
        e0, e1 = ego(_batch(env, obs)), ego(_batch(env, moved))
    torch.testing.assert_close(w0, w1)  # the world frame never reads the pose
    assert not torch.allclose(e0, e1)  # the same graphs seen from elsewhere
    # an encoder file keeps its frame: a world-frame encoder does not load into an egocentric one
    save_encoder(tmp_path / "encoder.pt", world, {"vision": "none", "graph_hidden": 32}, space)
    with pytest.raises(ValueError, match="kwarg node_frame: file 'world' vs extractor "
                                         "'egocentric'"):
        load_pretrained_encoder(ego, tmp_path / "encoder.pt",
                                {"vision": "none", "graph_hidden": 32, "node_frame": "egocentric"})


def test_equal_node_classes_and_acting_memo_by_frame():
    """World-frame batches and rollouts share nodes between steps; egocentric ones do not, so
    their encoders skip the search for equal nodes and the acting memo unless asked."""
    space = gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False).observation_space
    kinds = {"world": {}, "egocentric": {"node_frame": "egocentric"},
             "asked": {"node_frame": "egocentric", "dedupe": True, "acting_memo": True}}
    extractors = {name: ESSGGExtractor(space, vision="none", graph_hidden=16, **kw)
                  for name, kw in kinds.items()}
    dedupe = {name: [ext.lssg.dedupe, ext.gssg.dedupe] for name, ext in extractors.items()}
    assert dedupe == {"world": [True, True], "egocentric": [False, False],
                      "asked": [True, True]}
    memo = {name: [ext.lssg.reuse_graphs, ext.gssg.reuse_graphs, ext.gssg.reuse_states]
            for name, ext in extractors.items()}
    assert memo == {"world": [True] * 3, "egocentric": [False] * 3, "asked": [True] * 3}
