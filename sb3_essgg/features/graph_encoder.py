"""Scene-graph encoder of thesis 6.2.1: type embedding + position/visibility → 2 × HGTConv →
attention pooling over nodes and over edges → one 2·hidden vector per graph.

The padded observation batch (see :mod:`sb3_essgg.envs.observation`) becomes one disjoint graph
with vectorised index offsets (no Python loop over samples). Every relation is one HGT edge type,
and its reverse is another (``rev_<relation>``), so every node receives messages.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from sb3_essgg.features._pyg import AttentionalAggregation
from sb3_essgg.features.hgt import FastHGTConv
from sb3_essgg.features.node_classes import distinct_rows, refine
from sb3_essgg.features.state_memo import (
    NodeStateMemo,
    graph_keys,
    input_keys,
    neighbourhood_keys,
    weight_versions,
)
from sb3_essgg.scenes.scene import OBJECT_TYPES, RELATION_TYPES

NODE = "object"
#: Without gradients (acting, evaluation) equal-node classes are used from this many graphs on:
#: acting batches are one graph per env and gain nothing from them.
NO_GRAD_DEDUPE_MIN = 32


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
        graphs_per_pass: larger batches are encoded in slices of this many graphs (same
            result), so the per-edge tensors stay in cache. With the equal-node classes a
            10-env × 40-step update (time-major) measured 4.4–4.9 ms a step with 200 per
            pass against 5.2–5.5 with 100 and 5.1–5.4 with one pass of 400 (forward +
            backward, vision none, 1 thread).
        dedupe: in batches of several graphs (with gradients, or at least
            ``NO_GRAD_DEDUPE_MIN`` without), run each HGT layer once per class of nodes whose
            outputs are provably equal (:mod:`~sb3_essgg.features.node_classes`; consecutive
            steps share most of the GSSG) and gather; the same result to float rounding.
        reuse_states: inside an acting scope (:func:`~sb3_essgg.features.state_memo.acting_memo`:
            one rollout collection, no gradients, fewer than ``NO_GRAD_DEDUPE_MIN`` graphs)
            compute only node states not met earlier in the scope and take the others from a
            :class:`~sb3_essgg.features.state_memo.NodeStateMemo`; the same result to float
            rounding. Pays for the GSSG (consecutive steps share most of it: 10 envs, 40 steps
            27 → 16 ms a call); costs 5–10 % on the LSSG. Outside a scope: no effect.
        reuse_graphs: inside an acting scope, a graph met earlier in the scope (the same
            padded bytes) takes its remembered vector without any computation: a random walk
            repeats its LSSG (the pose) on 33 % of the steps of a 40-step rollout and its GSSG
            on 14 %.
    """

    def __init__(self, hidden: int = 256, heads: int = 4, layers: int = 2,
                 n_types: int = len(OBJECT_TYPES), n_relations: int = len(RELATION_TYPES),
                 node_features: int = 4, graphs_per_pass: int = 200,
                 dedupe: bool = True, reuse_states: bool = False,
                 reuse_graphs: bool = False) -> None:
        super().__init__()
        if graphs_per_pass < 1:
            raise ValueError(f"graphs_per_pass={graphs_per_pass!r}: expected ≥ 1")
        self.graphs_per_pass = graphs_per_pass
        self.dedupe = bool(dedupe)
        self.reuse_states, self.reuse_graphs = bool(reuse_states), bool(reuse_graphs)
        self.memo = NodeStateMemo()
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
        args = (node_types, node_features, node_mask, edge_index, edge_types, edge_mask)
        b, step = node_types.shape[0], self.graphs_per_pass
        if self.reuse_graphs and self._memo_serves(b):
            return self._remembered_graphs(args)
        if b <= step:
            return self._encode(*args)
        return torch.cat([self._encode(*(a[i:i + step] for a in args))
                          for i in range(0, b, step)])

    def _memo_serves(self, batch: int) -> bool:
        """Whether this call of ``batch`` graphs goes through the memo: inside an acting scope,
        without gradients, in eval mode, and a small (acting) batch. A call with gradients or
        in training mode ends the scope: the weights may change after it."""
        memo = self.memo
        if not memo.active:
            return False
        if torch.is_grad_enabled() or self.training:
            memo.close()
            return False
        memo.prepare(len(self.convs), weight_versions(self))  # afresh after a weight edit
        return batch < NO_GRAD_DEDUPE_MIN

    def _remembered_graphs(self, args: tuple[torch.Tensor, ...]) -> torch.Tensor:
        """:meth:`forward` through the memo: graphs met earlier in the acting scope (the same
        bytes) take their remembered vector, the others are encoded and remembered."""
        memo = self.memo
        keys = graph_keys([a.cpu().numpy() for a in args])
        vectors = memo.graph_vectors(keys)
        miss = [i for i, v in enumerate(vectors) if v is None]
        if miss:
            pick = torch.tensor(miss, device=args[0].device)
            fresh = self._encode(*(a.index_select(0, pick) for a in args))
            for row, i in zip(fresh, miss, strict=True):
                vectors[i] = memo.graphs[keys[i]] = row
        return torch.stack(vectors)

    def _encode(self, node_types: torch.Tensor, node_features: torch.Tensor,
                node_mask: torch.Tensor, edge_index: torch.Tensor, edge_types: torch.Tensor,
                edge_mask: torch.Tensor) -> torch.Tensor:
        """:meth:`forward` of one slice of the batch."""
        b = node_types.shape[0]
        node_mask, edge_mask = node_mask.bool(), edge_mask.bool()
        node_sel, node_batch, edges, edge_sel, edge_batch = flatten_padded(
            node_mask, edge_index.long(), edge_mask)
        types = node_types.reshape(-1)[node_sel].long()
        feats = node_features.reshape(-1, node_features.shape[-1])[node_sel]
        rel = edge_types.reshape(-1)[edge_sel].long()
        # Classes pay off in training batches of consecutive steps and in large no-grad batches
        # of stored steps, not in acting batches (one graph per env, different graphs).
        grad, big = torch.is_grad_enabled(), b >= NO_GRAD_DEDUPE_MIN
        if self.reuse_states and types.shape[0] and self._memo_serves(b):
            x, cls, parts = self._remembered_states(types, feats, edges, rel)
        else:
            dedupe = self.dedupe and b > 1 and (grad or big)
            x, cls = self._node_states(types, feats, edges, rel, dedupe=dedupe)
            parts = (self._edge_node_part(x), self._edge_relation_part())
        if cls is not None:  # node states as rows + a row per node: gather only where needed
            edges = cls[edges]
            node_summary = self.node_pool(x.index_select(0, cls), node_batch, dim_size=b)
        else:
            node_summary = self.node_pool(x, node_batch, dim_size=b)
        edge_vec = self._edge_vectors(*parts, edges, rel)
        edge_summary = self.edge_pool(edge_vec, edge_batch, dim_size=b)
        return torch.cat([node_summary, edge_summary], dim=-1)

    def _node_states(self, types: torch.Tensor, feats: torch.Tensor, edges: torch.Tensor,
                     rel: torch.Tensor, dedupe: bool) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The HGT layers' output per node, as (rows, row of each node).

        Args:
            types: (V,) long. feats: (V, F). edges: (2, L) long. rel: (L,) long relations.
            dedupe: run every layer once per class of nodes with provably equal outputs
                (:mod:`~sb3_essgg.features.node_classes`) instead of once per node.

        Returns:
            ``rows`` (U, hidden) and ``cls`` (V,) long with node v's state ``rows[cls[v]]``;
            without dedupe U = V and ``cls`` is None (row v is node v).
        """
        # Every relation is an edge type and its reverse another (``rev_<relation>``).
        src = torch.cat([edges[0], edges[1]])
        dst = torch.cat([edges[1], edges[0]])
        both_types = torch.cat([rel, rel + self.n_relations])
        if not dedupe or types.shape[0] == 0:
            x = self.type_embedding(types) + self.feature_proj(feats)
            both = torch.stack([src, dst])  # the same edges for every layer
            for conv in self.convs:
                x = conv.forward_single(x, both, both_types, NODE)
            return x, None
        cls, rep = distinct_rows(torch.cat([types.unsqueeze(1).to(feats.dtype), feats], 1))
        x = self.type_embedding(types.index_select(0, rep)) + self.feature_proj(
            feats.index_select(0, rep))
        for conv in self.convs:
            new_cls, new_rep = refine(cls, x.shape[0], src, dst, both_types,
                                      2 * self.n_relations)
            # Only the representatives' incoming edges: src as input rows, dst as outputs.
            into_rep = torch.zeros(cls.shape[0], dtype=torch.bool, device=cls.device)
            into_rep[new_rep] = True
            keep = into_rep.index_select(0, dst)
            ei = torch.stack([cls.index_select(0, src[keep]), new_cls.index_select(0, dst[keep])])
            x = conv.forward_single(x, ei, both_types[keep], NODE,
                                    out_rows=cls.index_select(0, new_rep))
            cls = new_cls
        return x, cls

    def _remembered_states(self, types: torch.Tensor, feats: torch.Tensor, edges: torch.Tensor,
                           rel: torch.Tensor
                           ) -> tuple[torch.Tensor, torch.Tensor, tuple[torch.Tensor, ...]]:
        """:meth:`_node_states` through the memo: only states not met earlier in the acting
        scope are computed. Same arguments; returns (rows, row of each node) and the two
        parts :meth:`_edge_vectors` gathers, also remembered."""
        memo, device = self.memo, types.device
        np_types = types.cpu().numpy()
        src, dst = edges[0].cpu().numpy(), edges[1].cpu().numpy()
        both_src, both_dst = np.concatenate([src, dst]), np.concatenate([dst, src])
        np_rel = rel.cpu().numpy()
        both_types = np.concatenate([np_rel, np_rel + self.n_relations])

        def embed(new: np.ndarray) -> torch.Tensor:
            pick = torch.from_numpy(new).to(device)
            return self.type_embedding(types[pick]) + self.feature_proj(feats[pick])

        ids = memo.rows(0, input_keys(np_types, feats.cpu().numpy()), embed)
        for layer, conv in enumerate(self.convs):
            keys = neighbourhood_keys(ids, both_src, both_dst, both_types, 2 * self.n_relations)

            def attend(new: np.ndarray, ids: np.ndarray = ids, layer: int = layer,
                       conv: FastHGTConv = conv) -> torch.Tensor:
                slot = np.full(ids.shape[0], -1, dtype=np.int64)
                slot[new] = np.arange(new.shape[0])
                into = slot[both_dst] >= 0  # only the edges into the new states' nodes
                # Only the table rows these edges and outputs read, renumbered 0..R-1.
                used, local = np.unique(np.concatenate([ids[both_src[into]], ids[new]]),
                                        return_inverse=True)
                n_in = int(into.sum())
                pick = torch.from_numpy(used).to(device)
                ei = torch.from_numpy(np.stack([local[:n_in], slot[both_dst[into]]]))
                kqv = memo.derived(f"kqv{layer}", layer, conv.project).index_select(0, pick)
                return conv.forward_single(
                    memo.states[layer].data.index_select(0, pick), ei.to(device),
                    torch.from_numpy(both_types[into]).to(device), NODE,
                    out_rows=torch.from_numpy(local[n_in:]).to(device), kqv=kqv)

            ids = memo.rows(layer + 1, keys, attend)
        rows, cls = np.unique(ids, return_inverse=True)
        pick, last = torch.from_numpy(rows).to(device), len(self.convs)
        per_node = memo.derived("edge", last, self._edge_node_part)
        rel_part = memo.constant("relations", self._edge_relation_part)
        return (memo.states[last].data.index_select(0, pick),
                torch.from_numpy(cls.reshape(-1)).to(device),
                (per_node.index_select(0, pick), rel_part))

    def _edge_node_part(self, x: torch.Tensor) -> torch.Tensor:
        """``edge_proj``'s linear layer on node rows x (R, hidden) as source and as destination
        → (R, 2·hidden) (source ‖ destination block), for :meth:`_edge_vectors`."""
        _, w_src, w_dst = self.edge_proj[0].weight.split(self.hidden, dim=1)
        return x @ torch.cat([w_src, w_dst], 0).t()

    def _edge_relation_part(self) -> torch.Tensor:
        """``edge_proj``'s linear layer on every relation embedding, with its bias →
        (n_relations, hidden), for :meth:`_edge_vectors`."""
        lin = self.edge_proj[0]
        w_rel = lin.weight[:, :self.hidden]
        return nn.functional.linear(self.relation_embedding.weight, w_rel, lin.bias)

    def _edge_vectors(self, per_node: torch.Tensor, rel_part: torch.Tensor, edges: torch.Tensor,
                      rel: torch.Tensor) -> torch.Tensor:
        """``edge_proj([relation_embedding ‖ x_src ‖ x_dst])`` for every edge → (L, hidden),
        from :meth:`_edge_node_part` (rows indexed by ``edges`` (2, L)) and
        :meth:`_edge_relation_part` (indexed by ``rel`` (L,)).

        The linear layer is split by input block, so its node parts run once per node and its
        relation part once per relation type, then three rows are gathered per edge: the same
        result as projecting the (L, 3·hidden) concatenation, at a fraction of the cost."""
        src_part, dst_part = per_node.view(-1, 2, self.hidden).unbind(1)
        out = (rel_part.index_select(0, rel) + src_part.index_select(0, edges[0])
               + dst_part.index_select(0, edges[1]))
        return self.edge_proj[1:](out)
