"""PlaceGraph: hand-checked nodes and edges, capacities, and the extractor's place encoder."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from poses import blocked_ahead
from stable_baselines3.common.preprocessing import preprocess_obs

import sb3_essgg  # noqa: F401
from sb3_essgg.envs.motion import AHEAD
from sb3_essgg.envs.place_graph import PLACE_RELATIONS, PLACE_TYPES, PlaceGraph
from sb3_essgg.features import ESSGGExtractor

VISITED, BLOCKED = PLACE_TYPES.index("visited"), PLACE_TYPES.index("blocked")
WALKED = PLACE_RELATIONS.index("walked")


def make(max_steps: int = 40) -> PlaceGraph:
    return PlaceGraph(gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False,
                               max_steps=max_steps))


def places(obs: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(node types, node features, edge pairs (L, 2), edge types) of the real slots."""
    n = obs["places_node_mask"].astype(bool)
    e = obs["places_edge_mask"].astype(bool)
    return (obs["places_node_types"][n], obs["places_node_features"][n],
            obs["places_edge_index"][:, e].T, obs["places_edge_types"][e])


def test_hand_checked_walk_turn_and_return():
    env = make()
    obs, _ = env.reset(seed=0, options={"pose": (-1.0, 1.0, 180)})
    assert env.observation_space.contains(obs)
    types, feats, edges, _ = places(obs)
    assert types.tolist() == [VISITED] and edges.shape == (0, 2)
    assert feats[0].tolist() == pytest.approx([-1.0, 0.0, 1.0, 0.25])  # one heading faced
    obs, _, _, _, info = env.step(np.array([1, 0]))  # facing −z: MoveAhead to z = 0.75
    assert info["move_success"]
    obs, *_ = env.step(np.array([0, 2]))  # turn right, same cell
    types, feats, edges, etypes = places(obs)
    assert types.tolist() == [VISITED, VISITED]
    assert feats[1].tolist() == pytest.approx([-1.0, 0.0, 0.75, 0.5])  # two headings faced
    assert edges.tolist() == [[0, 1]] and etypes.tolist() == [WALKED]
    # Back to the start (MoveRight facing −x goes to +z): no new node, the same edge once;
    # the start cell has now been faced at 180° and 270°.
    obs, *_ = env.step(np.array([4, 0]))
    types, feats, edges, _ = places(obs)
    assert len(types) == 2 and edges.tolist() == [[0, 1]]
    assert feats[0, 3] == pytest.approx(0.5)
    assert env.observation_space.contains(obs)
    obs, _ = env.reset(seed=1, options={"pose": (-1.0, 1.0, 180)})
    assert places(obs)[0].tolist() == [VISITED]  # a reset forgets the episode


def test_failed_move_adds_the_blocked_cell_once():
    env = make()
    x, z, k, c = blocked_ahead(env.unwrapped.scene)
    obs, _ = env.reset(options={"pose": (x, z, 90 * k)})
    for _ in range(2):  # the same failed move twice: one node, one edge
        obs, _, _, _, info = env.step(np.array([1, 0]))
        assert not info["move_success"]
    types, feats, edges, etypes = places(obs)
    assert types.tolist() == [VISITED, BLOCKED]
    blocked = (c[0] + AHEAD[k][0]) * 0.25, (c[1] + AHEAD[k][1]) * 0.25
    assert feats[1].tolist() == pytest.approx([blocked[0], 0.0, blocked[1], 1.0])
    assert edges.tolist() == [[0, 1]] and etypes.tolist() == [PLACE_RELATIONS.index("blocked")]


def test_a_random_walk_to_the_cap_fits_and_matches_its_poses():
    env = make(max_steps=30)
    assert env.observation_space["places_node_types"].shape == (31,)
    assert env.observation_space["places_edge_types"].shape == (30,)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    cells = {tuple(np.round(obs["pose"][:2] / 0.25).astype(int))}
    done = False
    while not done:
        obs, _, term, trunc, _ = env.step(np.array([rng.integers(1, 5), rng.integers(0, 3)]))
        cells.add(tuple(np.round(obs["pose"][:2] / 0.25).astype(int)))
        assert env.observation_space.contains(obs)
        done = term or trunc
    types, feats, _, _ = places(obs)
    visited = {tuple(np.round(f[[0, 2]] / 0.25).astype(int)) for f in feats[types == VISITED]}
    assert visited == cells


def _features(extractor: ESSGGExtractor, obs: dict) -> torch.Tensor:
    batch = {k: torch.as_tensor(v)[None] for k, v in obs.items()}
    with torch.no_grad():
        return extractor(preprocess_obs(batch, extractor._observation_space))


def test_extractor_reads_the_place_graph_with_its_own_encoder():
    env = make()
    space = env.observation_space
    with pytest.raises(ValueError, match="PlaceGraph"):
        ESSGGExtractor(env.env.observation_space, vision="none", graphs=("gssg", "places"))
    torch.manual_seed(0)
    ex = ESSGGExtractor(space, vision="none", graph_hidden=16, graph_layers=1,
                        node_frame="egocentric", graphs=("gssg", "places"))
    plain = ESSGGExtractor(space, vision="none", graph_hidden=16, graph_layers=1,
                           node_frame="egocentric", graphs=("gssg",))
    assert ex.features_dim == plain.features_dim + 2 * 16
    assert ex.places.type_embedding.num_embeddings == len(PLACE_TYPES)
    obs, _ = env.reset(seed=0, options={"pose": (-1.0, 1.0, 180)})
    before = _features(ex, obs)
    moved = dict(obs)
    for key in ("places_node_features",):  # the same GSSG, another place memory
        moved[key] = obs[key].copy()
        moved[key][0, 3] = 1.0
    after = _features(ex, moved)
    n = plain.features_dim
    assert torch.equal(before[0, :n], after[0, :n])  # action embedding + GSSG unchanged
    assert not torch.allclose(before[0, n:], after[0, n:])  # the place part reads the memory
