"""PyG's ``HGTConv`` with a CPU-friendly relation transform.

Without pyg-lib, ``HGTConv`` copies *every* source node once per edge type and applies the
per-(head, edge type) key/value matrices through ``HeteroLinear.forward_naive``, a Python loop
whose backward copies one large tensor per (head, edge type) pair: seconds per batch with
46 edge types × 4 heads on CPU. :class:`FastHGTConv` keeps HGTConv's parameters, state dict,
attention (``message``) and output transform, and only changes *where* the relation transform
is applied: per edge (``k_j W_k[r]``, ``v_j W_v[r]``) instead of per node × edge type, which is
the same arithmetic on far fewer rows. A test checks equality with ``HGTConv`` to 1e-5.
"""

from __future__ import annotations

import torch
from torch import Tensor
from torch_geometric.nn import HGTConv


class FastHGTConv(HGTConv):
    """Drop-in :class:`torch_geometric.nn.HGTConv` (same arguments and parameters).

    ``forward(x_dict, edge_index_dict)``: node features per type (N_t, C) and edge indices
    per edge type (2, L_t) → output features per destination node type (N_t, out_channels).
    """

    def forward(self, x_dict: dict[str, Tensor], edge_index_dict: dict[tuple, Tensor]
                ) -> dict[str, Tensor]:
        h, d = self.heads, self.out_channels // self.heads
        n_types = len(self.edge_types)
        kqv = self.kqv_lin(x_dict)
        k_dict, q_dict, v_dict = {}, {}, {}
        for key, val in kqv.items():
            k, q, v = torch.tensor_split(val, 3, dim=1)
            k_dict[key], q_dict[key], v_dict[key] = (t.view(-1, h, d) for t in (k, q, v))
        q, dst_offset = self._cat(q_dict)
        heads = torch.arange(h, device=q.device)
        ks, vs, p_rel, dsts = [], [], [], []
        for edge_type, ei in edge_index_dict.items():
            src, _, dst = edge_type
            # HeteroLinear type index of (head, edge type) is head * n_types + type offset.
            idx = heads * n_types + self.edge_types_map[edge_type]
            ks.append(torch.einsum("ehd,hdf->ehf", k_dict[src][ei[0]], self.k_rel.weight[idx]))
            vs.append(torch.einsum("ehd,hdf->ehf", v_dict[src][ei[0]], self.v_rel.weight[idx]))
            p_rel.append(self.p_rel["__".join(edge_type)].expand(ei.size(1), -1))
            dsts.append(ei[1] + dst_offset[dst])
        if not ks:  # no edges at all: every node aggregates nothing, as in HGTConv
            ks, vs = [q.new_zeros(0, h, d)], [q.new_zeros(0, h, d)]
            p_rel, dsts = [q.new_zeros(0, h)], [torch.zeros(0, dtype=torch.long,
                                                            device=q.device)]
        k_e, v_e = torch.cat(ks, 0), torch.cat(vs, 0)
        # Each edge gets its own "source row", so message() sees k_j = k_e, v_j = v_e.
        edge_index = torch.stack([torch.arange(k_e.size(0), device=q.device), torch.cat(dsts)])
        out = self.propagate(edge_index, k=k_e, q=q, v=v_e, edge_attr=torch.cat(p_rel, 0),
                             size=(k_e.size(0), q.size(0)))
        out_dict = {}
        for node_type, start in dst_offset.items():
            if node_type in self.dst_node_types:
                out_dict[node_type] = out[start:start + q_dict[node_type].size(0)]
        a_dict = self.out_lin({k: torch.nn.functional.gelu(v) for k, v in out_dict.items()})
        for node_type in out_dict:
            o = a_dict[node_type]
            if o.size(-1) == x_dict[node_type].size(-1):
                alpha = self.skip[node_type].sigmoid()
                o = alpha * o + (1 - alpha) * x_dict[node_type]
            out_dict[node_type] = o
        return out_dict
