"""Where the agent has been, as a graph: the place graph an HGT encoder reads beside the GSSG.

The GSSG tells a policy which objects it has seen, not which parts of the kitchen it has covered
or which moves failed; the explorers keep that in a memory map. :class:`PlaceGraph` keeps it as
a third padded graph instead, built **only from the agent's own observations** (its pose, the
action it took, ``info["move_success"]``), in the format of :mod:`sb3_essgg.envs.observation`
under the prefix ``places``:

* nodes — every grid cell the agent has stood on (type 0, ``visited``), and every cell a move
  tried to enter and failed (type 1, ``blocked``), in order of first appearance;
* node features — x, y = 0, z (m, world frame: the cell's centre) and a fourth column in
  [0, 1]: for a visited cell the fraction of the four headings the agent has faced there (1 =
  it has looked all round), for a blocked cell 1;
* edges — ``walked`` (relation 0) between two cells a step moved the agent across, ``blocked``
  (relation 1) from a cell to the cell a failed move from it tried to enter; each pair once.

A step adds at most one cell (the one it reached, or the one it failed to enter) and one edge,
so ``max_steps`` steps fit in ``max_steps + 1`` nodes and ``max_steps`` edges. The encoder
(``ESSGGExtractor(graphs=(..., "places"))``) turns the positions egocentric like the object
nodes' (:mod:`sb3_essgg.features.node_frame`), so the fourth column reaches it as its
``visibility`` (and ``underseen`` = 1 − column / 0.8: how far from looked-all-round a cell is).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_essgg.envs.motion import N_HEADINGS, heading_of, move_target
from sb3_essgg.envs.observation import POSITION_LIMIT

PREFIX = "places"
PLACE_TYPES = ("visited", "blocked")
PLACE_RELATIONS = ("walked", "blocked")
GRID = 0.25  # m per cell: the env's motion step


def place_graph_spaces(max_nodes: int, max_edges: int) -> dict[str, spaces.Box]:
    """The six ``places_*`` Boxes (the layout of :mod:`sb3_essgg.envs.observation`)."""
    n, e = max_nodes, max_edges
    low = np.tile(np.array([-POSITION_LIMIT, 0.0, -POSITION_LIMIT, 0.0], np.float32), (n, 1))
    high = np.tile(np.array([POSITION_LIMIT, 0.0, POSITION_LIMIT, 1.0], np.float32), (n, 1))
    return {
        f"{PREFIX}_node_types": spaces.Box(0, len(PLACE_TYPES) - 1, (n,), np.int64),
        f"{PREFIX}_node_features": spaces.Box(low, high, dtype=np.float32),
        f"{PREFIX}_node_mask": spaces.Box(0, 1, (n,), np.int8),
        f"{PREFIX}_edge_index": spaces.Box(0, n - 1, (2, e), np.int64),
        f"{PREFIX}_edge_types": spaces.Box(0, len(PLACE_RELATIONS) - 1, (e,), np.int64),
        f"{PREFIX}_edge_mask": spaces.Box(0, 1, (e,), np.int8),
    }


class PlaceGraph(gym.Wrapper):
    """Adds the ``places_*`` graph (module docstring) to an ``ESSGG-v0`` Dict observation.

    Args:
        env: an ``ESSGG-v0`` env (any wrapper around it that keeps ``pose`` and passes
            ``info["move_success"]``).

    The observation keeps every key of ``env`` and gains the six ``places_*`` arrays: node
    types (N,) int64, node features (N, 4) float32, node mask (N,) int8, edge index (2, E)
    int64, edge types (E,) int64, edge mask (E,) int8, with N = max_steps + 1 and
    E = max_steps (the env's step cap).
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        if "pose" not in env.observation_space.spaces:
            raise ValueError("PlaceGraph needs the observation key 'pose'; the env has "
                             f"{sorted(env.observation_space.spaces)}")
        self.max_steps = int(env.unwrapped.max_steps)
        self.max_nodes, self.max_edges = self.max_steps + 1, self.max_steps
        self.observation_space = spaces.Dict({
            **env.observation_space.spaces,
            **place_graph_spaces(self.max_nodes, self.max_edges)})
        self._slot: dict[tuple[int, int], int] = {}
        self._type: list[int] = []
        self._faced: list[set[int]] = []
        self._edges: dict[tuple[int, int], int] = {}
        self._prev: tuple[tuple[int, int], int] | None = None

    def reset(self, **kwargs: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._slot, self._type, self._faced, self._edges = {}, [], [], {}
        self._prev = None
        self._record(obs, move=0, moved_ok=True)
        return self._observation(obs), info

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        move = int(np.asarray(action).reshape(-1)[0])
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._record(obs, move, bool(info.get("move_success", True)))
        return self._observation(obs), reward, terminated, truncated, info

    def _node(self, cell: tuple[int, int], kind: int) -> int:
        """Slot of ``cell``, added as ``kind`` if new (a cell is never both: a move fails
        only onto a cell that is not reachable)."""
        if cell not in self._slot:
            if len(self._type) >= self.max_nodes:
                raise RuntimeError(f"PlaceGraph: more than {self.max_nodes} places in "
                                   f"{self.max_steps} steps")
            self._slot[cell] = len(self._type)
            self._type.append(kind)
            self._faced.append(set())
        return self._slot[cell]

    def _record(self, obs: dict[str, np.ndarray], move: int, moved_ok: bool) -> None:
        pose = np.asarray(obs["pose"], dtype=np.float64)
        cell = (int(round(pose[0] / GRID)), int(round(pose[1] / GRID)))
        heading = heading_of(pose[2], pose[3])
        here = self._node(cell, 0)
        self._faced[here].add(heading)
        if self._prev is not None and move:
            pcell, pheading = self._prev
            if not moved_ok:
                target = self._node(move_target(pcell, pheading, move), 1)
                self._edges.setdefault((self._slot[pcell], target), 1)
            elif pcell != cell:
                pair = tuple(sorted((self._slot[pcell], here)))
                self._edges.setdefault(pair, 0)
        self._prev = (cell, heading)

    def _observation(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        n, e = self.max_nodes, self.max_edges
        types = np.zeros(n, np.int64)
        feats = np.zeros((n, 4), np.float32)
        mask = np.zeros(n, np.int8)
        k = len(self._type)
        types[:k] = self._type
        mask[:k] = 1
        for cell, slot in self._slot.items():
            look = 1.0 if self._type[slot] else len(self._faced[slot]) / N_HEADINGS
            feats[slot] = (cell[0] * GRID, 0.0, cell[1] * GRID, look)
        edge_index = np.zeros((2, e), np.int64)
        edge_types = np.zeros(e, np.int64)
        edge_mask = np.zeros(e, np.int8)
        m = len(self._edges)
        if m:
            edge_index[:, :m] = np.array(list(self._edges), dtype=np.int64).T
            edge_types[:m] = list(self._edges.values())
            edge_mask[:m] = 1
        return {**obs, f"{PREFIX}_node_types": types, f"{PREFIX}_node_features": feats,
                f"{PREFIX}_node_mask": mask, f"{PREFIX}_edge_index": edge_index,
                f"{PREFIX}_edge_types": edge_types, f"{PREFIX}_edge_mask": edge_mask}
