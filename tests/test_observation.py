"""The env's incrementally updated GSSG arrays equal a fresh encoding at every step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)


@pytest.mark.parametrize("mode", ["every_step", "once_per_position"])
def test_incremental_gssg_equals_full_encoding(mode):
    env = gym.make("ESSGG-v0", scenes=["FloorPlan1", "FloorPlan13"], max_steps=60,
                   visibility_update=mode)
    base = env.unwrapped
    rng = np.random.default_rng(7)
    for episode in range(4):
        obs, _ = env.reset(seed=episode)
        for _ in range(60):
            st = base.state
            nodes = np.asarray(st.node_order, dtype=np.int64)
            full = base.layout.encode("gssg", base.scene, nodes, st.V[nodes],
                                      np.asarray(st.edge_order, dtype=np.int64), st.slot)
            for key, value in full.items():
                np.testing.assert_array_equal(obs[key], value, err_msg=key)
                assert obs[key].dtype == value.dtype, key
            obs, _, term, trunc, _ = env.step(np.array([rng.integers(1, 5), rng.integers(3)]))
            if term or trunc:
                break
    assert len(base.state.node_order) > 10 and len(base.state.edge_order) > 10
