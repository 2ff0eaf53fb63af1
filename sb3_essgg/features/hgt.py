"""PyG's ``HGTConv`` with a CPU-friendly relation transform.

Without pyg-lib, ``HGTConv`` copies *every* source node once per edge type and applies the
per-(head, edge type) key/value matrices through ``HeteroLinear.forward_naive``, a Python loop
whose backward copies one large tensor per (head, edge type) pair: seconds per batch with
46 edge types × 4 heads on CPU. :class:`FastHGTConv` keeps HGTConv's parameters, state dict and
arithmetic, and only changes *where* and *how often* things are computed:

* the relation transform is applied per edge (``k_j W_k[r]``, ``v_j W_v[r]``) instead of per
  node × edge type — the same arithmetic on far fewer rows;
* all edges are gathered once (one ``index_select`` for keys and values together) and grouped
  by edge type, so each type costs one small batched matmul on a contiguous slice; the backward
  is one ``index_add`` instead of one full-size gradient tensor per edge type;
* the attention softmax and the sum aggregation use PyG's ``softmax`` and ``scatter`` directly
  (what ``HGTConv.message`` and its ``aggr="add"`` do), without the ``propagate`` machinery.

A test checks equality with ``HGTConv`` (outputs and gradients) to 1e-5.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from sb3_essgg.features._pyg import HGTConv, scatter, softmax


class FastHGTConv(HGTConv):
    """Drop-in :class:`torch_geometric.nn.HGTConv` (same arguments and parameters).

    ``forward(x_dict, edge_index_dict)``: node features per type (N_t, C) and edge indices
    per edge type (2, L_t) → output features per destination node type (N_t, out_channels).
    :meth:`forward_grouped` is the same layer for graphs with a single node type whose edges
    are already grouped by edge type (no dictionaries, fewer small ops).
    """

    def forward(self, x_dict: dict[str, Tensor], edge_index_dict: dict[tuple, Tensor]
                ) -> dict[str, Tensor]:
        kqv = self.kqv_lin(x_dict)
        # HGTConv's own helper: node types concatenated in x_dict order, with their offsets.
        kqv_all, offset = self._cat({t: kqv[t] for t in x_dict})
        srcs, dsts, type_ids, counts = [], [], [], []
        for edge_type, ei in edge_index_dict.items():
            src, _, dst = edge_type
            srcs.append(ei[0] + offset[src])
            dsts.append(ei[1] + offset[dst])
            type_ids.append(self.edge_types_map[edge_type])
            counts.append(ei.size(1))
        long = dict(dtype=torch.long, device=kqv_all.device)
        src = torch.cat(srcs) if srcs else torch.zeros(0, **long)
        dst = torch.cat(dsts) if dsts else torch.zeros(0, **long)
        agg = self._attend(kqv_all, src, dst, type_ids, counts, kqv_all.size(0))
        out_dict = {}
        for node_type, x in x_dict.items():
            if node_type in self.dst_node_types:
                out_dict[node_type] = agg[offset[node_type]:offset[node_type] + x.size(0)]
        a_dict = self.out_lin({k: torch.nn.functional.gelu(v) for k, v in out_dict.items()})
        return {t: self._skip(t, a_dict[t], x_dict[t]) for t in out_dict}

    def forward_grouped(self, x: Tensor, edge_index: Tensor, type_ids: list[int],
                        counts: list[int], node_type: str | None = None) -> Tensor:
        """One node type; ``edge_index`` (2, L) holds the edges of edge type ``type_ids[0]``
        first (``counts[0]`` of them), then those of ``type_ids[1]``, …; ``type_ids`` index
        ``self.edge_types``. x (N, C) → (N, out_channels)."""
        node_type = node_type or self.node_types[0]
        kqv = self.kqv_lin({node_type: x})[node_type]
        agg = self._attend(kqv, edge_index[0], edge_index[1], type_ids, counts, x.size(0))
        a = self.out_lin({node_type: torch.nn.functional.gelu(agg)})[node_type]
        return self._skip(node_type, a, x)

    def _skip(self, node_type: str, out: Tensor, x: Tensor) -> Tensor:
        if out.size(-1) == x.size(-1):
            alpha = self.skip[node_type].sigmoid()
            out = alpha * out + (1 - alpha) * x
        return out

    def _attend(self, kqv: Tensor, src: Tensor, dst: Tensor, type_ids: list[int],
                counts: list[int], n_nodes: int) -> Tensor:
        """HGT attention + sum aggregation. kqv (N, 3F) as ``kqv_lin`` gives it (k | q | v);
        src/dst (L,) global node indices grouped by edge type → (N, F)."""
        h, d = self.heads, self.out_channels // self.heads
        if src.numel() == 0:  # no edges: every node aggregates nothing, as in HGTConv
            return kqv.new_zeros(n_nodes, self.out_channels)
        # unbind (not slicing) so that the backward is one stack, not one zero-filled
        # full-size gradient per slice.
        k, q, v = kqv.view(-1, 3, h, d).unbind(1)
        kv = torch.stack([k, v], 1).view(-1, 2 * h, d).index_select(0, src)  # (L, 2H, D)
        k_rel, v_rel = self._relation_transform(kv.split(counts), type_ids)  # (H, L, D)
        p = torch.cat([self.p_rel["__".join(self.edge_types[t])] for t in type_ids], 0)
        p = p.repeat_interleave(torch.as_tensor(counts, device=kqv.device), dim=0)
        alpha = (q.index_select(0, dst) * k_rel.transpose(0, 1)).sum(-1) * p / math.sqrt(d)
        alpha = softmax(alpha, dst, num_nodes=n_nodes)  # (L, H)
        msg = v_rel.transpose(0, 1) * alpha.unsqueeze(-1)
        out = scatter(msg, dst, dim=0, dim_size=n_nodes, reduce="sum")
        return out.reshape(n_nodes, self.out_channels)

    def _relation_transform(self, chunks: tuple[Tensor, ...], type_ids: list[int]
                            ) -> tuple[Tensor, Tensor]:
        """Keys and values of the edges times their type's per-head matrices.

        ``chunks``: per edge type t (in ``type_ids`` order) its (n_t, 2H, D) keys ‖ values.
        Returns (k_rel, v_rel), each (H, L, D) with the edges in chunk order.

        HeteroLinear's type index of (head, edge type) is ``head * n_types + type``, so its
        weight viewed as (H, n_types, D, D) holds each edge type's per-head matrices. With
        gradients, the listed types' matrices are gathered once (the backward is one
        ``index_add``, not a full-size zero-filled gradient per type); without (acting), the
        matrices are read in place (no per-call copies of the weights).
        """
        h, d, n = self.heads, self.out_channels // self.heads, len(self.edge_types)
        wk, wv = self.k_rel.weight.view(h, n, d, d), self.v_rel.weight.view(h, n, d, d)
        rows = [chunk.transpose(0, 1) for chunk in chunks]  # (2H, n_t, D) each
        if torch.is_grad_enabled() and (wk.requires_grad or wv.requires_grad):
            types = torch.as_tensor(type_ids, device=wk.device)
            w = torch.cat([wk.index_select(1, types), wv.index_select(1, types)], 0)
            parts = [torch.bmm(r, w_t) for r, w_t in zip(rows, w.unbind(1), strict=True)]
            return torch.cat(parts, 1).view(2, h, -1, d).unbind(0)
        pairs = list(zip(rows, type_ids, strict=True))
        return (torch.cat([torch.bmm(r[:h], wk[:, t]) for r, t in pairs], 1),
                torch.cat([torch.bmm(r[h:], wv[:, t]) for r, t in pairs], 1))
