"""The acting memo of node states (sb3_essgg/features/state_memo.py): the features it gives
equal a fresh computation's while acting, it is really reused, it is never stale after the
weights change (optimiser steps, fused Adam, load_state_dict, in-place edits), and its keys
are exact."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
import torch

import sb3_essgg  # noqa: F401
from sb3_essgg.envs.observation import GRAPH_KEYS
from sb3_essgg.features import state_memo
from sb3_essgg.features.graph_encoder import GraphEncoder
from sb3_essgg.features.state_memo import input_keys, neighbourhood_keys


def _steps(n_envs: int, n_steps: int) -> list[list[torch.Tensor]]:
    """GSSG batches of ``n_envs`` random walks in FloorPlan1, one per step (acting calls)."""
    envs = [gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False, max_steps=200)
            for _ in range(n_envs)]
    rng = np.random.default_rng(0)
    obs = [env.reset(seed=i)[0] for i, env in enumerate(envs)]
    batches = []
    for _ in range(n_steps):
        batches.append([torch.as_tensor(np.stack([o[f"gssg_{k}"] for o in obs])).float()
                        for k in GRAPH_KEYS])
        obs = [env.step(np.array([rng.integers(1, 5), rng.integers(0, 3)]))[0] for env in envs]
    return batches


@pytest.fixture(scope="module")
def walks() -> list[list[torch.Tensor]]:
    return _steps(3, 12)


def _encoder(reuse: bool, graphs: bool | None = None) -> GraphEncoder:
    """Node-state reuse ``reuse``; whole-graph reuse ``graphs`` (default: the same)."""
    torch.manual_seed(0)
    return GraphEncoder(hidden=32, heads=4, reuse_states=reuse,
                        reuse_graphs=reuse if graphs is None else graphs)


def _acting(enc: GraphEncoder, batches: list[list[torch.Tensor]]) -> torch.Tensor:
    with torch.no_grad():
        return torch.stack([enc(*b) for b in batches])


def test_remembered_states_equal_fresh_ones_and_are_reused(walks):
    fresh, memo = _encoder(False), _encoder(True, graphs=False)
    want = _acting(fresh, walks)
    torch.testing.assert_close(_acting(memo, walks), want, atol=1e-5, rtol=1e-5)
    nodes = sum(int(b[2].sum()) for b in walks)
    rows = [t.n for t in memo.memo.states]
    assert len(rows) == 3 and 0 < rows[-1] < 0.6 * nodes  # most node states were reused
    # the batch composition does not matter: one env at a time from the same memo
    one = torch.stack([torch.cat([memo(*(a[i:i + 1] for a in b)) for i in range(3)])
                       for b in walks[:4]])
    torch.testing.assert_close(one, want[:4], atol=1e-5, rtol=1e-5)
    assert memo.memo.states[-1].n == rows[-1]  # nothing new to compute


def test_remembered_graphs_equal_fresh_ones_and_skip_all_work(walks):
    want = _acting(_encoder(False), walks)
    memo = _encoder(False, graphs=True)
    first = _acting(memo, walks)
    torch.testing.assert_close(first, want, atol=1e-5, rtol=1e-5)
    n_graphs = len(memo.memo.graphs)
    assert 0 < n_graphs <= 3 * len(walks)
    calls = []
    memo._encode = lambda *a: calls.append(a) or GraphEncoder._encode(memo, *a)
    repeated = _acting(memo, walks[::-1])  # every graph seen: nothing is encoded again
    assert torch.equal(repeated, first.flip(0))  # the remembered vectors themselves
    assert not calls and len(memo.memo.graphs) == n_graphs
    # a graph seen before next to a new one (other padding content): only the new is encoded
    noisy = [a.clone() for a in walks[0]]
    noisy[1][:, -1] = 5.0  # the last node slot is padding in these small graphs
    assert not noisy[2][:, -1].any()
    mixed = [torch.cat([a[:1], b[1:2]]) for a, b in zip(walks[1], noisy, strict=True)]
    torch.testing.assert_close(_acting(memo, [mixed])[0], torch.stack([want[1, 0], want[0, 1]]),
                               atol=1e-5, rtol=1e-5)
    assert len(calls) == 1 and calls[0][0].shape[0] == 1


def test_inference_mode_and_no_grad_calls_share_an_encoder(walks):
    enc, want = _encoder(True), _acting(_encoder(False), walks)
    for i, b in enumerate(walks):  # the memo's tables are inference tensors after the first
        with torch.inference_mode(i in (0, 6)), torch.no_grad():
            torch.testing.assert_close(enc(*b), want[i], atol=1e-5, rtol=1e-5)


def test_training_calls_do_not_use_the_memo(walks):
    enc = _encoder(True)
    out = enc(*walks[0])
    assert out.requires_grad and all(t.n == 0 for t in enc.memo.states)
    assert not enc.memo.graphs


@pytest.mark.parametrize("change", ["sgd", "fused_adam", "load_state_dict", "in_place", "to"])
def test_memo_is_never_stale_after_the_weights_change(walks, change):
    enc = _encoder(True)
    other = GraphEncoder(hidden=32, heads=4)  # built first: building bumps the memo's clock
    _acting(enc, walks[:6])  # fill the memo
    if change in ("sgd", "fused_adam"):
        opt = (torch.optim.SGD(enc.parameters(), lr=0.1) if change == "sgd" else
               torch.optim.Adam(enc.parameters(), lr=0.1, fused=True))
        enc(*walks[0]).square().sum().backward()
        opt.step()
    elif change == "load_state_dict":
        enc.load_state_dict(other.state_dict())
    elif change == "in_place":
        with torch.no_grad():
            enc.convs[0].kqv_lin.lins["object"].weight.mul_(2.0)
    else:
        enc.to(torch.float64).to(torch.float32)
    fresh = copy.deepcopy(enc)
    fresh.reuse_states = False
    torch.testing.assert_close(_acting(enc, walks), _acting(fresh, walks), atol=1e-5,
                               rtol=1e-5)


def test_copies_start_empty_and_the_memo_restarts_past_its_limit(walks, monkeypatch):
    enc = _encoder(True)
    want = _acting(enc, walks)
    for twin in (copy.deepcopy(enc), pickle.loads(pickle.dumps(enc))):
        assert all(t.n == 0 for t in twin.memo.states) or not twin.memo.states
        torch.testing.assert_close(_acting(twin, walks), want, atol=1e-5, rtol=1e-5)
    monkeypatch.setattr(state_memo, "MAX_ROWS", 60)
    small = _encoder(True)
    torch.testing.assert_close(_acting(small, walks), want, atol=1e-5, rtol=1e-5)
    assert sum(t.n for t in small.memo.states) < sum(t.n for t in enc.memo.states)


def test_a_failed_computation_leaves_no_dangling_rows(walks, monkeypatch):
    enc = _encoder(True, graphs=False)
    _acting(enc, walks[:3])
    conv = enc.convs[1]

    def broken(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(conv, "forward_single", broken)
    with pytest.raises(KeyboardInterrupt):
        _acting(enc, walks[3:6])
    monkeypatch.undo()
    torch.testing.assert_close(_acting(enc, walks), _acting(_encoder(False), walks), atol=1e-5,
                               rtol=1e-5)


def test_keys_are_exact():
    types = np.array([3, 3, 3, 4])
    feats = np.array([[0.5, 1.0], [0.5, 1.0], [0.5, -0.0], [0.5, 1.0]], dtype=np.float32)
    keys = input_keys(types, feats)
    assert keys[0] == keys[1] and len(set(keys)) == 3  # bitwise features, and the type counts
    ids = np.array([0, 0, 1, 2])
    # nodes 0 and 1 both receive (type 1 from row 1, type 0 from row 2), in another order;
    # node 2 receives from the same sources with the types swapped
    src, dst = np.array([2, 3, 3, 2, 2, 3]), np.array([0, 0, 1, 1, 2, 2])
    etype = np.array([1, 0, 0, 1, 0, 1])
    k = neighbourhood_keys(ids, src, dst, etype, n_types=2)
    assert k[0] == k[1] and k[0] != k[2] and k[3] != k[0]
    assert len(k[0]) == 8 * 3 and len(k[3]) == 8  # own row + one key per incoming edge
