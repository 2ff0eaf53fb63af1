"""Scene-graph encoder of thesis 6.2.1: type embedding + position/visibility → 2 × HGTConv →
attention pooling over nodes and over edges → one 2·hidden vector per graph.

The padded observation batch (see :mod:`sb3_essgg.envs.observation`) becomes one disjoint graph
with vectorised index offsets (no Python loop over samples). Every relation is one HGT edge type,
and its reverse is another (``rev_<relation>``), so every node receives messages.
"""

from __future__ import annotations

import torch
from torch import nn
from torch_geometric.nn import AttentionalAggregation

from sb3_essgg.features.hgt import FastHGTConv
from sb3_essgg.scenes.scene import OBJECT_TYPES, RELATION_TYPES

NODE = "object"


def flatten_padded(node_mask: torch.Tensor, edge_index: torch.Tensor, edge_mask: torch.Tensor
                   ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor,
                              torch.Tensor]:
    """Indices that turn a padded batch into one disjoint graph.

    Args:
        node_mask: (B, N) bool. edge_index: (B, 2, E) long node slots. edge_mask: (B, E) bool.

    Returns:
        node_sel: (B·N,) bool, which flattened slots are real nodes;
        node_batch: (V,) long, graph id of each real node;
        edges: (2, L) long, real edges in the compacted node numbering;
        edge_sel: (B·E,) bool, which flattened edge slots are real;
        edge_batch: (L,) long, graph id of each real edge.
    """
    b, n = node_mask.shape
    node_sel = node_mask.reshape(-1)
    # Compacted index of each flattened slot (valid only where node_sel).
    compact = torch.cumsum(node_sel.long(), 0) - 1
    node_batch = torch.arange(b, device=node_mask.device).repeat_interleave(n)[node_sel]
    offset = (torch.arange(b, device=node_mask.device) * n).view(b, 1, 1)
    flat_edges = (edge_index + offset).permute(1, 0, 2).reshape(2, -1)
    edge_sel = edge_mask.reshape(-1)
    edges = compact[flat_edges[:, edge_sel]]
    e = edge_mask.shape[1]
    edge_batch = torch.arange(b, device=node_mask.device).repeat_interleave(e)[edge_sel]
    return node_sel, node_batch, edges, edge_sel, edge_batch


class GraphEncoder(nn.Module):
    """Encode padded scene graphs into (B, 2·hidden) vectors.

    Args:
        hidden: HGT width (thesis 256); output is ``2 * hidden`` (node summary ‖ edge summary).
        heads: HGT attention heads (4). layers: HGT layers (2).
        n_types / n_relations: vocabulary sizes (default: the shipped ones).
        node_features: per-node float features in the observation (x, y, z, visibility).
    """

    def __init__(self, hidden: int = 256, heads: int = 4, layers: int = 2,
                 n_types: int = len(OBJECT_TYPES), n_relations: int = len(RELATION_TYPES),
                 node_features: int = 4) -> None:
        super().__init__()
        self.hidden, self.n_relations = hidden, n_relations
        self.out_dim = 2 * hidden
        self.type_embedding = nn.Embedding(n_types, hidden)
        self.feature_proj = nn.Linear(node_features, hidden)
        self.edge_types = [(NODE, f"r{i}", NODE) for i in range(n_relations)] + [
            (NODE, f"rev_r{i}", NODE) for i in range(n_relations)]
        metadata = ([NODE], self.edge_types)
        self.convs = nn.ModuleList(FastHGTConv(hidden, hidden, metadata, heads=heads)
                                   for _ in range(layers))
        self.relation_embedding = nn.Embedding(n_relations, hidden)
        self.edge_proj = nn.Sequential(nn.Linear(3 * hidden, hidden), nn.ReLU())
        self.node_pool = AttentionalAggregation(gate_nn=nn.Linear(hidden, 1))
        self.edge_pool = AttentionalAggregation(gate_nn=nn.Linear(hidden, 1))

    def forward(self, node_types: torch.Tensor, node_features: torch.Tensor,
                node_mask: torch.Tensor, edge_index: torch.Tensor, edge_types: torch.Tensor,
                edge_mask: torch.Tensor) -> torch.Tensor:
        """Shapes: node_types (B, N) long, node_features (B, N, F) float, node_mask (B, N),
        edge_index (B, 2, E) long, edge_types (B, E) long, edge_mask (B, E). → (B, 2·hidden).
        Padding content is ignored; an empty graph gives the zero vector."""
        b = node_types.shape[0]
        node_mask, edge_mask = node_mask.bool(), edge_mask.bool()
        node_sel, node_batch, edges, edge_sel, edge_batch = flatten_padded(
            node_mask, edge_index.long(), edge_mask)
        types = node_types.reshape(-1)[node_sel].long()
        feats = node_features.reshape(-1, node_features.shape[-1])[node_sel]
        x = self.type_embedding(types) + self.feature_proj(feats)
        rel = edge_types.reshape(-1)[edge_sel].long()
        if x.shape[0] > 0:
            # Only relation types present in the batch: HGTConv copies every source node once
            # per edge type it is given, so absent types would cost time for nothing.
            edge_dict = {}
            for i in torch.unique(rel).tolist():
                ei = edges[:, rel == i]
                edge_dict[self.edge_types[i]] = ei
                edge_dict[self.edge_types[self.n_relations + i]] = ei.flip(0)
            for conv in self.convs:
                x = conv({NODE: x}, edge_dict)[NODE]
        node_summary = self.node_pool(x, node_batch, dim_size=b)
        edge_vec = self.edge_proj(torch.cat(
            [self.relation_embedding(rel), x[edges[0]], x[edges[1]]], dim=-1))
        edge_summary = self.edge_pool(edge_vec, edge_batch, dim_size=b)
        return torch.cat([node_summary, edge_summary], dim=-1)
