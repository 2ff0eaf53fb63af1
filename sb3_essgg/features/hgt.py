"""PyG's ``HGTConv`` with a CPU-friendly relation transform.

Without pyg-lib, ``HGTConv`` copies *every* source node once per edge type and applies the
per-(head, edge type) key/value matrices through ``HeteroLinear.forward_naive``, a Python loop
whose backward copies one large tensor per (head, edge type) pair: seconds per batch with
46 edge types × 4 heads on CPU. :class:`FastHGTConv` keeps HGTConv's parameters, state dict and
arithmetic, and only changes *where*, *how often* and *in how many calls* things are computed:

* the relation matrices act once per distinct (edge type, destination node) — a *group* —
  instead of once per edge: the attention logit ``q_i·(k_j W_k[r])`` equals
  ``(q_i W_k[r]ᵀ)·k_j``, so the query is transformed per group; HGT's message
  ``α_e v_j W_v[r]`` is linear in ``v_j``, so ``Σ_e α_e v_j W_v[r] = (Σ_e α_e v_j) W_v[r]``:
  values are summed per group first and transformed after;
* with gradients, the transforms of all edge types present run as one batched matmul over a
  type-padded block when padding wastes little, else one matmul per type on one gather of the
  matrices; without gradients (acting) one matmul per type on the matrices in place — copying
  the present types' matrices (≈ 1 MB a layer) cost more than the calls it saves;
* optionally outputs only for given nodes, each naming its input row (``out_rows``): the graph
  encoder computes each class of provably equal nodes once (:mod:`.node_classes`);
* the attention softmax and the sum aggregation use PyG's ``softmax`` and ``scatter`` directly
  (what ``HGTConv.message`` and its ``aggr="add"`` do), without the ``propagate`` machinery.

Summation order differs from HGTConv's, so results agree to float rounding: tests check
outputs and gradients against ``HGTConv`` to 1e-5.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from sb3_essgg.features._pyg import HGTConv, scatter, softmax

#: A type-padded block may hold at most this many times the real rows (else: one matmul per type).
PAD_WASTE = 2.0
#: Below this many rows the padded block is used whatever the waste (few rows: calls dominate).
SMALL_ROWS = 512


class FastHGTConv(HGTConv):
    """Drop-in :class:`torch_geometric.nn.HGTConv` (same arguments and parameters).

    ``forward(x_dict, edge_index_dict)``: node features per type (N_t, C) and edge indices
    per edge type (2, L_t) → output features per destination node type (N_t, out_channels).
    :meth:`forward_single` is the same layer for graphs with a single node type, with the edge
    types as one tensor (no dictionaries, fewer small ops).
    """

    def forward(self, x_dict: dict[str, Tensor], edge_index_dict: dict[tuple, Tensor]
                ) -> dict[str, Tensor]:
        kqv = self.kqv_lin(x_dict)
        # HGTConv's own helper: node types concatenated in x_dict order, with their offsets.
        kqv_all, offset = self._cat({t: kqv[t] for t in x_dict})
        long = dict(dtype=torch.long, device=kqv_all.device)
        srcs, dsts, types = [torch.zeros(0, **long)], [torch.zeros(0, **long)], [
            torch.zeros(0, **long)]
        for edge_type, ei in edge_index_dict.items():
            src, _, dst = edge_type
            srcs.append(ei[0] + offset[src])
            dsts.append(ei[1] + offset[dst])
            types.append(torch.full((ei.size(1),), self.edge_types_map[edge_type], **long))
        agg = self._attend(kqv_all, None, torch.cat(srcs), torch.cat(dsts), torch.cat(types),
                           kqv_all.size(0))
        out_dict = {}
        for node_type, x in x_dict.items():
            if node_type in self.dst_node_types:
                out_dict[node_type] = agg[offset[node_type]:offset[node_type] + x.size(0)]
        a_dict = self.out_lin({k: torch.nn.functional.gelu(v) for k, v in out_dict.items()})
        return {t: self._skip(t, a_dict[t], x_dict[t]) for t in out_dict}

    def forward_single(self, x: Tensor, edge_index: Tensor, edge_type: Tensor,
                       node_type: str | None = None, out_rows: Tensor | None = None,
                       kqv: Tensor | None = None) -> Tensor:
        """The layer for one node type.

        Args:
            x: (R, C) input rows.
            edge_index: (2, L) long: source row of ``x``, destination output node.
            edge_type: (L,) long, each edge's index into ``self.edge_types``.
            node_type: the node type (default: the only one).
            out_rows: optional (U,) long, the input row of each output node (its own query
                and skip input). Default: one output per row of ``x`` (the plain layer).
                With it, nodes known to have equal outputs are computed once (see
                :mod:`sb3_essgg.features.node_classes`).
            kqv: optional (R, 3·out_channels), :meth:`project` of ``x`` computed before (the
                acting memo keeps it per row, :mod:`~sb3_essgg.features.state_memo`).

        Returns:
            (U, out_channels), U = R without ``out_rows``.
        """
        node_type = node_type or self.node_types[0]
        if kqv is None:
            kqv = self.project(x, node_type)
        n = x.size(0) if out_rows is None else out_rows.size(0)
        agg = self._attend(kqv, out_rows, edge_index[0], edge_index[1], edge_type, n)
        a = self.out_lin.lins[node_type](torch.nn.functional.gelu(agg))
        return self._skip(node_type, a, x if out_rows is None else x.index_select(0, out_rows))

    def project(self, x: Tensor, node_type: str | None = None) -> Tensor:
        """The key | query | value projection of rows x (R, C) → (R, 3·out_channels)."""
        # HeteroDictLinear's one Linear of the node type, without dictionaries
        return self.kqv_lin.lins[node_type or self.node_types[0]](x)

    def __getstate__(self) -> dict:
        # copies and pickles rebuild the views of _relation_matrices from their own parameters
        state = super().__getstate__()
        state.pop("_relation_cache", None)
        return state

    def _relation_matrices(self) -> tuple[tuple[Tensor, list[Tensor]],
                                          tuple[Tensor, list[Tensor]]]:
        """The key and value relation matrices, each as ``(weight (H, T, D, D), per type)``:
        keys transposed (queries are transformed by W_k[r]ᵀ), and ``per type`` the T views
        (H, D, D) of ``weight`` that :meth:`_TypeBlocks.matmul` reads without gradients.

        The views are kept while the parameters keep their storage: they share it, so they
        show every in-place update (fused Adam's too, which bumps no version), and a parameter
        given new storage (``.data =``, ``.to``) has a new address while the old storage is
        held by these views. At batch 1, indexing 10–20 types per matmul in Python cost about
        as much as the matmuls themselves.
        """
        h, n_types = self.heads, len(self.edge_types)
        d = self.out_channels // h
        key = (self.k_rel.weight.data_ptr(), self.v_rel.weight.data_ptr())
        cached = self.__dict__.get("_relation_cache")
        if cached is not None and cached[0] == key and not torch.is_grad_enabled():
            return cached[1]
        # HeteroLinear's type index is head·n_types + r
        wk = self.k_rel.weight.view(h, n_types, d, d).transpose(-1, -2)
        wv = self.v_rel.weight.view(h, n_types, d, d)
        if torch.is_grad_enabled():  # the views would carry this call's autograd graph
            return (wk, []), (wv, [])
        with torch.no_grad():
            out = (wk, list(wk.unbind(1))), (wv, list(wv.unbind(1)))
        self.__dict__["_relation_cache"] = (key, out)
        return out

    def _skip(self, node_type: str, out: Tensor, x: Tensor) -> Tensor:
        if out.size(-1) == x.size(-1):
            alpha = self.skip[node_type].sigmoid()
            out = alpha * out + (1 - alpha) * x
        return out

    def _attend(self, kqv: Tensor, out_rows: Tensor | None, src: Tensor, dst: Tensor,
                edge_type: Tensor, n_nodes: int) -> Tensor:
        """HGT attention + sum aggregation.

        kqv (R, 3F) as ``kqv_lin`` gives it (k | q | v) per row; ``out_rows`` (N,) the row of
        each output node (None: row = node); src (L,) rows, dst (L,) output nodes; edge_type
        (L,) → (N, F). Internally head-major: (H, rows, D).
        """
        h, d = self.heads, self.out_channels // self.heads
        if src.numel() == 0:  # no edges: every node aggregates nothing, as in HGTConv
            return kqv.new_zeros(n_nodes, self.out_channels)
        k, q, v = kqv.view(-1, 3, h, d).permute(1, 2, 0, 3).unbind(0)  # (H, R, D) each
        # Groups = distinct (edge type, destination), sorted by type. Keys: q_i·(k_j W_k[r]) =
        # (q_i W_k[r]ᵀ)·k_j, so queries are transformed once per group; values are summed per
        # group first and transformed after (the message is linear in v_j).
        groups, group_of_edge = torch.unique(edge_type * n_nodes + dst, return_inverse=True)
        g_dst = groups % n_nodes
        g_row = g_dst if out_rows is None else out_rows.index_select(0, g_dst)
        blocks = _TypeBlocks(groups // n_nodes)
        wk, wv = self._relation_matrices()
        q_rel = blocks.matmul(q.index_select(1, g_row), *wk)  # (H, G, D)
        # Only the present types' priors enter the graph: an absent type's prior keeps no
        # gradient (None, as in HGTConv), so optimisers skip it as they do today.
        p = torch.cat([self.p_rel["__".join(self.edge_types[t])]
                       for t in blocks.present_list])  # (P, H)
        p = p.t().index_select(1, blocks.position.index_select(0, group_of_edge))  # (H, L)
        alpha = (q_rel.index_select(1, group_of_edge) * k.index_select(1, src)).sum(-1)
        alpha = softmax(alpha * p / math.sqrt(d), dst, num_nodes=n_nodes, dim=1)  # (H, L)
        msg = v.index_select(1, src) * alpha.unsqueeze(-1)  # (H, L, D)
        summed = scatter(msg, group_of_edge, dim=1, dim_size=groups.numel(), reduce="sum")
        out = scatter(blocks.matmul(summed, *wv), g_dst, dim=1, dim_size=n_nodes, reduce="sum")
        return out.permute(1, 0, 2).reshape(n_nodes, self.out_channels)


class _TypeBlocks:
    """Rows sorted by edge type, laid out for per-type matrix products.

    ``types`` (G,) long, sorted. :attr:`present` (P,) the types that occur, :attr:`position`
    (G,) each row's index into ``present``. :meth:`matmul` multiplies, with gradients, in one
    batched matmul over a (present types × longest run) block when the block is small or
    mostly real rows; otherwise one matmul per present type.
    """

    def __init__(self, types: Tensor) -> None:
        self.present, counts = torch.unique_consecutive(types, return_counts=True)
        self.present_list, self.sizes = self.present.tolist(), counts.tolist()
        n, n_present, device = types.numel(), len(self.sizes), types.device
        self.position = torch.repeat_interleave(torch.arange(n_present, device=device), counts,
                                                output_size=n)
        self.longest = max(self.sizes)
        self.padded = torch.is_grad_enabled() and n_present * self.longest <= max(
            PAD_WASTE * n, SMALL_ROWS)
        if self.padded:  # slot of row i: its type's block row, then its rank within the type
            starts = torch.cumsum(counts, 0) - counts
            shift = torch.arange(n_present, device=device) * self.longest - starts
            self.slot = torch.arange(n, device=device) + shift.index_select(0, self.position)

    def matmul(self, rows: Tensor, weight: Tensor, per_type: list[Tensor]) -> Tensor:
        """rows (H, G, D) × weight (H, T, D, D) of each row's type → (H, G, D); without
        gradients ``per_type`` gives type t's matrices (H, D, D) as ``per_type[t]``."""
        h, n, d = rows.shape
        if self.padded:
            p = len(self.sizes)
            w = weight.index_select(1, self.present).reshape(h * p, d, d)
            block = rows.new_zeros(h, p * self.longest, d).index_copy(1, self.slot, rows)
            out = torch.bmm(block.view(h * p, self.longest, d), w)
            return out.view(h, p * self.longest, d).index_select(1, self.slot)
        if torch.is_grad_enabled():
            # One gather of the present types' matrices: its backward is one index_add, not a
            # zero-filled full-size gradient per type.
            mats = weight.index_select(1, self.present).unbind(1)
        else:  # no gradient: read the matrices in place, no copies
            mats = [per_type[t] for t in self.present_list]
        return torch.cat([torch.bmm(part, m) for part, m in
                          zip(rows.split(self.sizes, 1), mats, strict=True)], 1)
