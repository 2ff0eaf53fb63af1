"""Exact classes of graph nodes whose encodings must be equal (Weisfeiler–Lehman refinement).

An HGT layer's output at a node is a function of the node's own input and the *multiset* of
(edge type, source input) pairs over its incoming edges — attention softmax and sum are
permutation invariant. So two nodes with the same input row and the same multiset get the same
output, and after k layers two nodes whose k-hop neighbourhoods refine to the same class do.
A batch of consecutive steps repeats most of the global graph (a 40-step rollout of the
training kitchens: 2,214 GSSG nodes, 685 classes after two refinements), so the graph encoder
runs each layer once per class and gathers — the same numbers, a fraction of the work.

Classes are exact, not hashed: candidate classes come from two modular hashes of each node's
sorted incoming-edge keys, and every node's keys are then compared with its class
representative's; on any mismatch (a hash collision) the refinement gives up and returns one
class per node, which is always correct.
"""

from __future__ import annotations

import torch
from torch import Tensor

#: A prime below 2³¹ and two (multiplier, increment) pairs: products stay below 2⁶².
_PRIME = 2_147_483_629
_MIX = ((1_103_515_245, 12_345), (1_664_525, 1_013_904_223))


def _mix(key: Tensor, mul: int, inc: int) -> Tensor:
    """A pseudo-random map of keys into [0, _PRIME): affine, then squared twice. (A linear map
    would make the sum over a multiset depend only on the sum of its keys.)"""
    m = (key * mul + inc) % _PRIME
    m = (m * m + inc) % _PRIME
    return (m * m + mul) % _PRIME


def distinct_rows(rows: Tensor) -> tuple[Tensor, Tensor]:
    """Group equal rows.

    Args:
        rows: (N, C) any dtype; rows are equal when every column compares equal.

    Returns:
        ``cls`` (N,) long, each row's class in [0, U); ``rep`` (U,) long, one row of each class.
    """
    n = rows.shape[0]
    order = torch.arange(n, device=rows.device)
    for col in range(rows.shape[1] - 1, -1, -1):  # stable sorts, last column first: lexsort
        order = order.index_select(0, torch.argsort(rows[order, col], stable=True))
    ranked = rows.index_select(0, order)
    new = torch.ones(n, dtype=torch.bool, device=rows.device)
    new[1:] = (ranked[1:] != ranked[:-1]).any(1)
    cls = torch.empty(n, dtype=torch.long, device=rows.device)
    cls[order] = torch.cumsum(new.long(), 0) - 1
    return cls, order[new]


def refine(cls: Tensor, n_cls: int, src: Tensor, dst: Tensor, edge_type: Tensor,
           n_types: int) -> tuple[Tensor, Tensor]:
    """One refinement: classes by (own class, multiset of (edge type, source class)).

    Args:
        cls: (N,) long node classes in [0, n_cls). src/dst: (L,) long node indices of the
            edges (messages flow src → dst). edge_type: (L,) long in [0, n_types).

    Returns:
        ``(cls, rep)`` as :func:`distinct_rows`: the refined classes (each within one class of
        ``cls``) and a representative node of each.
    """
    n = cls.shape[0]
    key = edge_type * n_cls + cls.index_select(0, src)  # < n_types · n_cls
    order = torch.argsort(dst * (n_types * n_cls) + key)
    dst_sorted, key_sorted = dst.index_select(0, order), key.index_select(0, order)
    degree = torch.bincount(dst, minlength=n)
    columns = [cls, degree]
    for mul, inc in _MIX:
        columns.append(torch.zeros(n, dtype=torch.long, device=cls.device)
                       .index_add_(0, dst_sorted, _mix(key_sorted, mul, inc)) % _PRIME)
    new_cls, rep = distinct_rows(torch.stack(columns, 1))
    # Exact check: the j-th sorted key of every node equals the j-th of its representative
    # (same degree is guaranteed by the degree column).
    start = torch.cumsum(degree, 0) - degree
    rank = torch.arange(key_sorted.shape[0], device=cls.device) - start.index_select(0,
                                                                                   dst_sorted)
    rep_of_edge = rep.index_select(0, new_cls.index_select(0, dst_sorted))
    twin = key_sorted.index_select(0, start.index_select(0, rep_of_edge) + rank)
    if not torch.equal(twin, key_sorted):  # a hash collision: fall back to one class per node
        identity = torch.arange(n, device=cls.device)
        return identity, identity
    return new_cls, rep
