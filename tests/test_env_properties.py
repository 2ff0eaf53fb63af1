"""Property tests: thousands of random steps over all 13 shipped kitchens."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sb3_essgg  # noqa: F401
from sb3_essgg.envs.graph_state import VISIBILITY_MODES
from sb3_essgg.scenes import list_scenes

SCENES = list_scenes()


@pytest.fixture(scope="module")
def envs() -> dict:
    """One env over all kitchens per visibility mode (module-scoped: built once, not at import)."""
    return {mode: gym.make("ESSGG-v0", scenes="all", observe_rgb=False, max_steps=40,
                           visibility_update=mode) for mode in VISIBILITY_MODES}


actions = st.lists(st.tuples(st.integers(0, 4), st.integers(0, 2)), min_size=1, max_size=60)


def _run(env, scene, seed, acts):
    obs, info = env.reset(seed=seed, options={"scene": scene})
    trace = [(obs, 0.0, info)]
    for a in acts:
        obs, r, term, trunc, info = env.step(np.array(a))
        trace.append((obs, r, info))
        if term or trunc:
            break
    return trace


def _check_invariants(env, trace) -> int:
    space = env.observation_space
    prev_v = None
    prev_recall = prev_edge = -1.0
    for obs, r, info in trace:
        assert space.contains(obs), [k for k in obs if not space[k].contains(obs[k])]
        assert np.isfinite(r)
        state = env.unwrapped.state
        v = state.V.copy()
        assert np.all((v >= 0) & (v <= 1)) and np.all(np.isfinite(v))
        if prev_v is not None:
            assert np.all(v >= prev_v)  # eq. 15 is monotone
        assert info["node_recall"] >= prev_recall and info["edge_recall"] >= prev_edge
        # Masks are prefixes and edges point at real nodes.
        for g in ("lssg", "gssg"):
            k, m = int(obs[f"{g}_node_mask"].sum()), int(obs[f"{g}_edge_mask"].sum())
            assert obs[f"{g}_node_mask"][:k].all() and obs[f"{g}_edge_mask"][:m].all()
            assert np.all(obs[f"{g}_edge_index"][:, :m] < k)
        assert int(obs["gssg_node_mask"].sum()) >= int(obs["lssg_node_mask"].sum())
        prev_v, prev_recall, prev_edge = v, info["node_recall"], info["edge_recall"]
    return len(trace) - 1


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=st.sampled_from(SCENES), mode=st.sampled_from(VISIBILITY_MODES),
       seed=st.integers(0, 2**31 - 1), acts=actions)
def test_invariants_hold_on_hypothesis_walks(envs, scene, mode, seed, acts):
    _check_invariants(envs[mode], _run(envs[mode], scene, seed, acts))


@pytest.mark.slow
def test_invariants_hold_on_long_random_walks(envs):
    """Stop-free random walks (full 40-step episodes): every scene × mode, > 5,000 steps."""
    rng = np.random.default_rng(0)
    steps = 0
    for env in envs.values():
        for scene in SCENES:
            for _ in range(4):
                acts = [(int(m), int(r)) for m, r in zip(rng.integers(1, 5, 40),
                                                         rng.integers(0, 3, 40), strict=True)]
                steps += _check_invariants(env, _run(env, scene, int(rng.integers(1 << 30)),
                                                     acts))
    assert steps == 3 * len(SCENES) * 4 * 40


@settings(max_examples=25, deadline=None)
@given(scene=st.sampled_from(SCENES), seed=st.integers(0, 2**31 - 1), acts=actions)
def test_same_seed_same_episode(envs, scene, seed, acts):
    a = _run(envs["every_step"], scene, seed, acts)
    b = _run(envs["every_step"], scene, seed, acts)
    assert len(a) == len(b)
    for (oa, ra, ia), (ob, rb, ib) in zip(a, b, strict=True):
        assert ra == rb and ia["pose"] == ib["pose"]
        for k in oa:
            np.testing.assert_array_equal(oa[k], ob[k])
