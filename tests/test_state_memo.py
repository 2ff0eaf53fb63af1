"""The acting memo of node states (sb3_essgg/features/state_memo.py): inside an acting scope
the features it gives equal a fresh computation's and it is really reused; a scope starts and
ends empty (exceptions included) and a guarded one ends when its guard fails; outside a scope it
never serves, whatever changed the weights (param.data writes, functional_call, optimiser steps,
load_state_dict, in-place edits); inside one an in-place edit, load_state_dict or a replaced
parameter is detected and the next call equals a fresh one; a call with gradients or in
training mode computes afresh and ends the scope; its keys are exact. The rollout collections
that enter the scope: tests/test_acting_memo_rollouts.py."""

from __future__ import annotations

import copy
import gc
import pickle

import gymnasium as gym
import numpy as np
import pytest
import torch

import sb3_essgg  # noqa: F401
from sb3_essgg.envs.observation import GRAPH_KEYS
from sb3_essgg.features import state_memo
from sb3_essgg.features.graph_encoder import GraphEncoder
from sb3_essgg.features.state_memo import (
    NodeStateMemo,
    acting_memo,
    close_acting_memo,
    input_keys,
    neighbourhood_keys,
)

TOL = dict(atol=1e-5, rtol=1e-5)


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


def _encoder(reuse: bool, graphs: bool | None = None, seed: int = 0) -> GraphEncoder:
    """Node-state reuse ``reuse``; whole-graph reuse ``graphs`` (default: the same)."""
    torch.manual_seed(seed)
    return GraphEncoder(hidden=32, heads=4, reuse_states=reuse,
                        reuse_graphs=reuse if graphs is None else graphs)


def _acting(enc: GraphEncoder, batches: list[list[torch.Tensor]]) -> torch.Tensor:
    """Acting calls (eval mode, no gradients) on each batch, in whatever scope is open."""
    enc.eval()
    with torch.no_grad():
        return torch.stack([enc(*b) for b in batches])


def _fresh(enc: GraphEncoder) -> GraphEncoder:
    """A copy of ``enc`` that never uses a memo: the reference computation."""
    fresh = copy.deepcopy(enc)
    fresh.reuse_states = fresh.reuse_graphs = False
    return fresh


def is_empty(memo: NodeStateMemo) -> bool:
    """No graph, state, derived row or constant remembered."""
    tables = (*memo.states, *memo.derived_rows.values())
    return (not memo.graphs and not memo.constants and not any(memo.books)
            and all(t.n == 0 for t in tables))


def test_remembered_states_equal_fresh_ones_and_are_reused(walks):
    fresh, memo = _encoder(False), _encoder(True, graphs=False)
    want = _acting(fresh, walks)
    with acting_memo(memo):
        torch.testing.assert_close(_acting(memo, walks), want, **TOL)
        nodes = sum(int(b[2].sum()) for b in walks)
        rows = [t.n for t in memo.memo.states]
        assert len(rows) == 3 and 0 < rows[-1] < 0.6 * nodes  # most node states were reused
        hits = memo.memo.hits
        # the batch composition does not matter: one env at a time from the same memo
        with torch.no_grad():
            one = torch.stack([torch.cat([memo(*(a[i:i + 1] for a in b)) for i in range(3)])
                               for b in walks[:4]])
        torch.testing.assert_close(one, want[:4], **TOL)
        assert memo.memo.states[-1].n == rows[-1]  # nothing new to compute
        assert memo.memo.hits > hits
    assert not memo.memo.active and is_empty(memo.memo)


def test_remembered_graphs_equal_fresh_ones_and_skip_all_work(walks):
    want = _acting(_encoder(False), walks)
    memo = _encoder(False, graphs=True)
    with acting_memo(memo):
        first = _acting(memo, walks)
        torch.testing.assert_close(first, want, **TOL)
        n_graphs = len(memo.memo.graphs)
        assert 0 < n_graphs <= 3 * len(walks)
        calls = []
        memo._encode = lambda *a: calls.append(a) or GraphEncoder._encode(memo, *a)
        repeated = _acting(memo, walks[::-1])  # every graph seen: nothing is encoded again
        assert torch.equal(repeated, first.flip(0))  # the remembered vectors themselves
        assert not calls and len(memo.memo.graphs) == n_graphs
        # a graph seen before next to a new one (other padding content): only it is encoded
        noisy = [a.clone() for a in walks[0]]
        noisy[1][:, -1] = 5.0  # the last node slot is padding in these small graphs
        assert not noisy[2][:, -1].any()
        mixed = [torch.cat([a[:1], b[1:2]]) for a, b in zip(walks[1], noisy, strict=True)]
        torch.testing.assert_close(_acting(memo, [mixed])[0],
                                   torch.stack([want[1, 0], want[0, 1]]), **TOL)
        assert len(calls) == 1 and calls[0][0].shape[0] == 1


def test_inference_mode_and_no_grad_calls_share_an_encoder(walks):
    enc, want = _encoder(True), _acting(_encoder(False), walks)
    enc.eval()
    with acting_memo(enc):
        for i, b in enumerate(walks):  # the memo's tables are inference tensors after the first
            with torch.inference_mode(i in (0, 6)), torch.no_grad():
                torch.testing.assert_close(enc(*b), want[i], **TOL)
        assert enc.memo.hits > 0


@pytest.mark.parametrize("call", ["grad", "train_mode"])
def test_a_training_call_computes_afresh_and_ends_the_scope(walks, call):
    enc = _encoder(True)
    with acting_memo(enc):
        _acting(enc, walks[:3])
        assert enc.memo.states[-1].n > 0
        if call == "grad":
            out = enc(*walks[0])
            assert out.requires_grad
        else:
            enc.train()
            with torch.no_grad():
                out = enc(*walks[0])
        assert not enc.memo.active and is_empty(enc.memo)
        torch.testing.assert_close(out, _acting(_fresh(enc), walks[:1])[0], **TOL)
        hits = enc.memo.hits
        _acting(enc, walks[:3])  # the scope is over: nothing is remembered or served
        assert enc.memo.hits == hits and is_empty(enc.memo)


@pytest.mark.parametrize("optimiser", ["sgd", "fused_adam"])
def test_an_update_inside_a_scope_is_not_served_stale_features(walks, optimiser):
    enc = _encoder(True)
    opt = (torch.optim.SGD(enc.parameters(), lr=0.1) if optimiser == "sgd" else
           torch.optim.Adam(enc.parameters(), lr=0.1, fused=True))
    with acting_memo(enc):
        before = _acting(enc, walks)  # fill the memo
        enc.train()
        enc(*walks[0]).square().sum().backward()
        opt.step()
        got = _acting(enc, walks)
    torch.testing.assert_close(got, _acting(_fresh(enc), walks), **TOL)
    assert not torch.allclose(got, before, atol=1e-3)  # the step changed the features


def _change(enc: GraphEncoder, how: str, other: GraphEncoder, batch: list[torch.Tensor]
            ) -> None:
    """Change ``enc``'s weights: to ``other``'s, in place, or by an SGD step on ``batch``."""
    if how == "param_data":  # how SB3's polyak_update writes: no version counter moves
        for p, q in zip(enc.parameters(), other.parameters(), strict=True):
            p.data.copy_(q.data)
    elif how == "load_state_dict":
        enc.load_state_dict(other.state_dict())
    elif how == "in_place":
        with torch.no_grad():
            enc.convs[0].kqv_lin.lins["object"].weight.mul_(2.0)
    else:
        opt = torch.optim.SGD(enc.parameters(), lr=0.1)
        enc.train()
        enc(*batch).square().sum().backward()
        opt.step()


@pytest.mark.parametrize("how", ["param_data", "load_state_dict", "in_place", "sgd"])
def test_outside_a_scope_the_memo_never_serves(walks, how):
    enc = _encoder(True)
    with acting_memo(enc):
        before = _acting(enc, walks)  # fill the memo, then leave the scope
    _change(enc, how, _encoder(False, seed=1), walks[0])
    hits = enc.memo.hits
    got = _acting(enc, walks)
    torch.testing.assert_close(got, _acting(_fresh(enc), walks), **TOL)
    assert not torch.allclose(got, before, atol=1e-3)  # the change mattered
    assert enc.memo.hits == hits and is_empty(enc.memo)


@pytest.mark.parametrize("how", ["load_state_dict", "in_place", "replaced"])
def test_a_weight_edit_inside_a_scope_is_detected(walks, how):
    enc, other = _encoder(True), _encoder(False, seed=1)
    with acting_memo(enc):
        before = _acting(enc, walks)  # fill the memo, then edit the weights in the scope
        if how == "replaced":
            enc.feature_proj.weight = torch.nn.Parameter(other.feature_proj.weight.clone())
        else:
            _change(enc, how, other, walks[0])
        got = _acting(enc, walks)
        assert enc.memo.active  # the scope goes on, from the new weights
    torch.testing.assert_close(got, _acting(_fresh(enc), walks), **TOL)
    assert not torch.allclose(got, before, atol=1e-3)  # the edit mattered


def test_a_param_data_write_inside_a_scope_needs_close_acting_memo(walks):
    enc, other = _encoder(True), _encoder(False, seed=1)
    with acting_memo(enc):
        _acting(enc, walks)
        _change(enc, "param_data", other, walks[0])
        close_acting_memo(enc)  # the documented duty: .data moves no version counter
        got = _acting(enc, walks)
    torch.testing.assert_close(got, _acting(_fresh(enc), walks), **TOL)


def test_a_guarded_scope_ends_when_its_guard_fails(walks):
    enc, running = _encoder(True), [True]
    with acting_memo(enc, guard=lambda: running[0]):
        _acting(enc, walks[:4])
        assert enc.memo.active and not is_empty(enc.memo)
        running[0] = False  # what the caller guarded is over (left by an exception)
        assert not enc.memo.active and is_empty(enc.memo)
        hits = enc.memo.hits
        _acting(enc, walks[:4])
        assert enc.memo.hits == hits and is_empty(enc.memo)


def test_functional_call_outside_a_scope_uses_the_given_parameters(walks):
    enc, other = _encoder(True), _encoder(False, seed=1).eval()
    with acting_memo(enc):
        _acting(enc, walks)
    params = dict(other.named_parameters())
    enc.eval()
    with torch.no_grad():
        for b in walks[:4]:
            torch.testing.assert_close(torch.func.functional_call(enc, params, tuple(b)),
                                       other(*b), **TOL)
            torch.testing.assert_close(enc(*b), _fresh(enc)(*b), **TOL)  # its own weights


def test_a_scope_starts_and_ends_empty_even_on_exceptions(walks):
    enc = _encoder(True)
    with acting_memo(enc) as opened:
        assert opened == [enc.memo] and enc.memo.active and is_empty(enc.memo)
        _acting(enc, walks[:4])
        with acting_memo(enc) as inner:  # nested: the outer scope keeps it
            assert inner == []
        assert enc.memo.active and enc.memo.graphs
    assert not enc.memo.active and is_empty(enc.memo)
    with pytest.raises(RuntimeError, match="env failed"), acting_memo(enc):
        _acting(enc, walks[:4])
        assert not is_empty(enc.memo)
        raise RuntimeError("env failed")
    assert not enc.memo.active and is_empty(enc.memo)


def test_a_stale_scope_does_not_close_a_newer_one(walks):
    enc = _encoder(True)
    stale = acting_memo(enc)  # left open, as by an exception that skipped its exit
    stale.__enter__()
    close_acting_memo(enc)
    assert not enc.memo.active
    with acting_memo(enc):
        _acting(enc, walks[:4])
        del stale  # finalised by the garbage collector, at whatever point
        gc.collect()
        assert enc.memo.active and enc.memo.graphs
    assert not enc.memo.active and is_empty(enc.memo)


def test_copies_start_closed_and_the_memo_restarts_past_its_limit(walks, monkeypatch):
    enc = _encoder(True)
    with acting_memo(enc):
        want = _acting(enc, walks)
        for twin in (copy.deepcopy(enc), pickle.loads(pickle.dumps(enc))):
            assert not twin.memo.active and is_empty(twin.memo)
            torch.testing.assert_close(_acting(twin, walks), want, **TOL)
        full = sum(t.n for t in enc.memo.states)
    monkeypatch.setattr(state_memo, "MAX_ROWS", 60)
    small = _encoder(True)
    with acting_memo(small):
        torch.testing.assert_close(_acting(small, walks), want, **TOL)
        assert 0 < sum(t.n for t in small.memo.states) < full


def test_a_failed_computation_leaves_no_dangling_rows(walks, monkeypatch):
    enc = _encoder(True, graphs=False)
    with acting_memo(enc):
        _acting(enc, walks[:3])

        def broken(*args, **kwargs):
            raise KeyboardInterrupt

        monkeypatch.setattr(enc.convs[1], "forward_single", broken)
        with pytest.raises(KeyboardInterrupt):
            _acting(enc, walks[3:6])
        monkeypatch.undo()
        torch.testing.assert_close(_acting(enc, walks), _acting(_encoder(False), walks), **TOL)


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
