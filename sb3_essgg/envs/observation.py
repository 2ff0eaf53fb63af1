"""Fixed-shape, padded encoding of scene graphs for a Gymnasium ``Dict`` observation.

SB3 cannot take ``spaces.Graph``, so each graph (``"lssg"`` local, ``"gssg"`` global) becomes six
padded arrays plus masks, with capacities ``max_nodes`` / ``max_edges``:

=====================  =======  ===============  =========================================
key                    dtype    shape            meaning
=====================  =======  ===============  =========================================
``{g}_node_types``     int64    (max_nodes,)     object type index (``OBJECT_TYPES``), 0 pad
``{g}_node_features``  float32  (max_nodes, 4)   x, y, z (m, world frame), visibility [0,1]
``{g}_node_mask``      int8     (max_nodes,)     1 = real node, 0 = padding
``{g}_edge_index``     int64    (2, max_edges)   [source; target] node slots, 0 pad
``{g}_edge_types``     int64    (max_edges,)     relation index (``RELATION_TYPES``), 0 pad
``{g}_edge_mask``      int8     (max_edges,)     1 = real edge, 0 = padding
=====================  =======  ===============  =========================================

Node slots: LSSG nodes in the order AI2-THOR listed them for the pose; GSSG nodes in order of
first sighting. Real nodes/edges always occupy the leading slots. Visibility is ``v`` of the
current view in the LSSG and the aggregated ``V`` (eq. 15) in the GSSG.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from sb3_essgg.scenes.scene import OBJECT_TYPES, RELATION_TYPES, Scene

#: Bound on |x|, |y|, |z| in metres declared in the observation space (AI2-THOR rooms are < 15 m).
POSITION_LIMIT = 50.0
#: Columns of ``{g}_node_features``: position (m, world frame) and visibility.
NODE_FEATURES = ("x", "y", "z", "visibility")
#: The six arrays of a padded graph, in this order everywhere: ``{prefix}_{key}``.
GRAPH_KEYS = ("node_types", "node_features", "node_mask", "edge_index", "edge_types",
              "edge_mask")
#: (low, high) declared in the observation space per NODE_FEATURES column.
_FEATURE_BOUNDS = {"x": (-POSITION_LIMIT, POSITION_LIMIT), "y": (-POSITION_LIMIT, POSITION_LIMIT),
                   "z": (-POSITION_LIMIT, POSITION_LIMIT), "visibility": (0.0, 1.0)}


@dataclass(frozen=True)
class GraphLayout:
    """Capacities of the padded graphs. Defaults fit every shipped scene (≤ 85 objects, ≤ 70
    visible at once, ≤ 164 relations); :meth:`check` names a scene that does not fit."""

    max_nodes: int = 96
    max_edges: int = 192

    def check(self, scene: Scene) -> None:
        if scene.n_objects > self.max_nodes:
            raise ValueError(
                f"scene {scene.name!r} has {scene.n_objects} objects but max_nodes="
                f"{self.max_nodes}; pass a larger max_nodes"
            )
        if scene.n_edges > self.max_edges:
            raise ValueError(
                f"scene {scene.name!r} has {scene.n_edges} relations but max_edges="
                f"{self.max_edges}; pass a larger max_edges"
            )

    def spaces(self, prefix: str) -> dict[str, spaces.Space]:
        n, e = self.max_nodes, self.max_edges
        low, high = np.array([_FEATURE_BOUNDS[f] for f in NODE_FEATURES], dtype=np.float32).T
        return {
            f"{prefix}_node_types": spaces.Box(0, len(OBJECT_TYPES) - 1, (n,), np.int64),
            f"{prefix}_node_features": spaces.Box(
                np.tile(low, (n, 1)), np.tile(high, (n, 1)), dtype=np.float32
            ),
            f"{prefix}_node_mask": spaces.Box(0, 1, (n,), np.int8),
            f"{prefix}_edge_index": spaces.Box(0, n - 1, (2, e), np.int64),
            f"{prefix}_edge_types": spaces.Box(0, len(RELATION_TYPES) - 1, (e,), np.int64),
            f"{prefix}_edge_mask": spaces.Box(0, 1, (e,), np.int8),
        }

    def encode(self, prefix: str, scene: Scene, nodes: np.ndarray, visibility: np.ndarray,
               edges: np.ndarray, slot_of: np.ndarray) -> dict[str, np.ndarray]:
        """Padded arrays of a graph (new arrays, never views of shared state).

        Args:
            nodes: (K,) scene node indices in slot order.
            visibility: (K,) visibility per slot.
            edges: (L,) scene edge indices in edge order.
            slot_of: (N,) slot of each scene node (only entries of ``nodes`` are read).
        """
        k, m = len(nodes), len(edges)
        types = np.zeros(self.max_nodes, dtype=np.int64)
        feats = np.zeros((self.max_nodes, len(NODE_FEATURES)), dtype=np.float32)
        mask = np.zeros(self.max_nodes, dtype=np.int8)
        types[:k] = scene.object_types[nodes]
        feats[:k, :3] = scene.positions[nodes]
        feats[:k, 3] = visibility
        mask[:k] = 1
        eidx = np.zeros((2, self.max_edges), dtype=np.int64)
        etype = np.zeros(self.max_edges, dtype=np.int64)
        emask = np.zeros(self.max_edges, dtype=np.int8)
        if m:
            eidx[:, :m] = slot_of[scene.edges[edges]].T
            etype[:m] = scene.edge_types[edges]
            emask[:m] = 1
        return {
            f"{prefix}_node_types": types,
            f"{prefix}_node_features": feats,
            f"{prefix}_node_mask": mask,
            f"{prefix}_edge_index": eidx,
            f"{prefix}_edge_types": etype,
            f"{prefix}_edge_mask": emask,
        }


class LSSGCache:
    """Least-recently-used store of encoded LSSG arrays per pose.

    The LSSG of a pose never changes, so an env encodes it once per pose it visits. Bounded:
    one entry is ≈ 7 KB, and 20 envs visiting all 8,096 poses of the kitchens would otherwise
    hold ≈ 1 GB. Entries are shared: callers must copy before handing them out.
    """

    def __init__(self, max_poses: int = 2048) -> None:
        if int(max_poses) < 1:
            raise ValueError(f"lssg_cache_poses={max_poses!r}: expected a positive integer")
        self.max_poses = int(max_poses)
        self._store: OrderedDict[Hashable, dict[str, np.ndarray]] = OrderedDict()

    def __len__(self) -> int:
        return len(self._store)

    def get(self, key: Hashable, encode: Callable[[], dict[str, np.ndarray]]
            ) -> dict[str, np.ndarray]:
        """The arrays stored for ``key`` (e.g. ``(scene, pose)``), ``encode()``-d on a miss."""
        arrays = self._store.get(key)
        if arrays is None:
            arrays = self._store[key] = encode()
            if len(self._store) > self.max_poses:
                self._store.popitem(last=False)
        else:
            self._store.move_to_end(key)
        return arrays


class GSSGArrays:
    """The padded GSSG of one episode, updated in place as the graph grows.

    Between two steps the GSSG only gains nodes and edges at the end of its slot order and
    changes V of known nodes, so re-encoding it whole every step (six fresh arrays) is
    wasted work: :meth:`update` writes the new slots and the V column, :meth:`arrays` hands
    out copies. Same values as ``GraphLayout.encode("gssg", …)``.
    """

    def __init__(self, layout: GraphLayout, scene: Scene) -> None:
        self.scene = scene
        n, e = layout.max_nodes, layout.max_edges
        self._types = np.zeros(n, dtype=np.int64)
        self._feats = np.zeros((n, len(NODE_FEATURES)), dtype=np.float32)
        self._mask = np.zeros(n, dtype=np.int8)
        self._eidx = np.zeros((2, e), dtype=np.int64)
        self._etype = np.zeros(e, dtype=np.int64)
        self._emask = np.zeros(e, dtype=np.int8)
        self._nodes = np.zeros(n, dtype=np.int64)  # scene node index per slot
        self._k = self._m = 0

    def update(self, node_order: list[int], edge_order: list[int], V: np.ndarray,
               slot: np.ndarray) -> None:
        """Bring the arrays to the GSSG's current ``node_order`` / ``edge_order`` (slot order)
        and aggregated visibility ``V`` (N,); ``slot`` (N,) is each scene node's slot."""
        k, m, scene = len(node_order), len(edge_order), self.scene
        if k > self._k:
            new = np.asarray(node_order[self._k:], dtype=np.int64)
            self._nodes[self._k:k] = new
            self._types[self._k:k] = scene.object_types[new]
            self._feats[self._k:k, :3] = scene.positions[new]
            self._mask[self._k:k] = 1
            self._k = k
        self._feats[:k, 3] = V[self._nodes[:k]]
        if m > self._m:
            new_e = np.asarray(edge_order[self._m:], dtype=np.int64)
            self._eidx[:, self._m:m] = slot[scene.edges[new_e]].T
            self._etype[self._m:m] = scene.edge_types[new_e]
            self._emask[self._m:m] = 1
            self._m = m

    def arrays(self, prefix: str = "gssg") -> dict[str, np.ndarray]:
        """Copies of the six padded arrays, keyed ``{prefix}_{GRAPH_KEYS[i]}``."""
        parts = (self._types, self._feats, self._mask, self._eidx, self._etype, self._emask)
        return {f"{prefix}_{key}": a.copy() for key, a in zip(GRAPH_KEYS, parts, strict=True)}


def check_observation_keys(observation: object, space: spaces.Space, who: str) -> None:
    """A ValueError naming ``who`` and the missing and unexpected keys when ``observation``
    is not a dict with exactly the keys of the ``Dict`` ``space`` (nothing for other spaces)."""
    if not isinstance(space, spaces.Dict):
        return
    want = list(space.spaces)
    if not isinstance(observation, dict):
        raise ValueError(f"{who}: expected an observation dict with the keys {want}, got "
                         f"{type(observation).__name__}")
    missing = [k for k in want if k not in observation]
    unexpected = sorted(map(str, set(observation) - set(want)))
    if missing or unexpected:
        raise ValueError(f"{who}: the observation's keys do not match the policy's "
                         f"observation space: missing {missing}, unexpected {unexpected} "
                         f"(expected {want})")
