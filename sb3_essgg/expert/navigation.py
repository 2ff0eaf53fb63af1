"""Navigation on a scene's reachable grid: the env's step rule and BFS shortest paths.

Positions are the rows ``p`` of ``Scene.grid_xz`` (0.25 m grid cells), headings the indices
``k ∈ {0, 1, 2, 3}`` (``90·k`` degrees), poses ``p * 4 + k`` as in :class:`Scene`.

Distances are counted in env steps:

* between positions — the BFS distance on the 4-connected reachable grid: one 0.25 m move per
  step; since the agent can also strafe (MoveLeft / MoveRight) and step back, every one of the
  four grid directions is available whatever its heading, so the heading never lengthens a path;
* between poses — ``max(grid distance, rotations)``, rotations ∈ {0, 1, 2}: each step moves first
  and then may also turn 90°, so turning is free while walking and only costs steps when the
  walk is shorter than the turn.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from sb3_essgg.envs.motion import AHEAD, MOVES, ROTATIONS
from sb3_essgg.scenes.scene import N_HEADINGS, Scene

#: Distance between positions in different connected components of the grid (never a real one).
UNREACHABLE = 10**6
#: All 14 non-Stop ``(move, rotate)`` actions, in ``move * 3 + rotate`` order.
NON_STOP_ACTIONS: tuple[tuple[int, int], ...] = tuple(
    (m, r) for m in range(len(MOVES)) for r in range(len(ROTATIONS)) if (m, r) != (0, 0)
)


def rotation_distance(k1: np.ndarray | int, k2: np.ndarray | int) -> np.ndarray | int:
    """Circular distance between heading indices, in 90° rotations (0, 1 or 2)."""
    d = (np.asarray(k2) - np.asarray(k1)) % N_HEADINGS
    out = np.minimum(d, N_HEADINGS - d)
    return int(out) if out.ndim == 0 else out


class GridGraph:
    """The reachable grid of a scene as a graph, with all-pairs BFS distances.

    Attributes:
        scene: the scene.
        cells: (P, 2) int64 integer grid cells of the positions.
        neighbours: (P, 4) int64, position index one step along ``AHEAD[d]`` (heading ``d``'s
            "ahead" direction), -1 where that cell is not reachable.
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.cells = np.array([scene.cell(float(x), float(z)) for x, z in scene.grid_xz],
                              dtype=np.int64).reshape(-1, 2)
        self.neighbours = np.array(
            [[scene.position_index_of_cell((int(cx) + dx, int(cz) + dz)) for dx, dz in AHEAD]
             for cx, cz in self.cells], dtype=np.int64).reshape(-1, N_HEADINGS)
        self._dist: np.ndarray | None = None

    @property
    def n_positions(self) -> int:
        return int(self.cells.shape[0])

    def position(self, cell: tuple[int, int]) -> int:
        """Position index of an integer cell (-1 if not reachable)."""
        return self.scene.position_index_of_cell((int(cell[0]), int(cell[1])))

    @property
    def distances(self) -> np.ndarray:
        """(P, P) int64 BFS distances in moves; :data:`UNREACHABLE` across components.

        Computed once, by expanding all P breadth-first searches together: row ``s`` holds the
        frontier of the search from ``s``; one sweep per distance level (≤ the grid diameter).
        """
        if self._dist is None:
            n = self.n_positions
            dist = np.full((n, n), UNREACHABLE, dtype=np.int64)
            reached = np.eye(n, dtype=bool)
            frontier = reached.copy()
            np.fill_diagonal(dist, 0)
            padded = np.where(self.neighbours >= 0, self.neighbours, n)  # n = a dummy column
            level = 0
            while frontier.any():
                level += 1
                # A cell joins the next frontier if one of its neighbours is in this frontier.
                f = np.concatenate([frontier, np.zeros((n, 1), dtype=bool)], axis=1)
                nxt = f[:, padded].any(axis=2) & ~reached
                dist[nxt] = level
                reached |= nxt
                frontier = nxt
            dist.setflags(write=False)
            self._dist = dist
        return self._dist

    def bfs(self, source: int) -> np.ndarray:
        """(P,) int64 moves from position ``source`` to every position (plain BFS, one source)."""
        n = self.n_positions
        dist = np.full(n, UNREACHABLE, dtype=np.int64)
        dist[source] = 0
        queue = [int(source)]
        for p in queue:  # the list grows while iterating: a FIFO queue
            for q in self.neighbours[p]:
                if q >= 0 and dist[q] == UNREACHABLE:
                    dist[q] = dist[p] + 1
                    queue.append(int(q))
        return dist

    def pose_distances(self, poses_a: np.ndarray, poses_b: np.ndarray) -> np.ndarray:
        """(len(a), len(b)) int64 steps from each pose in ``a`` to each pose in ``b``:
        ``max(grid distance, rotations)`` (see the module docstring)."""
        a = np.asarray(poses_a, dtype=np.int64)
        b = np.asarray(poses_b, dtype=np.int64)
        grid = self.distances[np.ix_(a // N_HEADINGS, b // N_HEADINGS)]
        rot = rotation_distance(a[:, None] % N_HEADINGS, b[None, :] % N_HEADINGS)
        return np.maximum(grid, rot)

    def shortest_path(self, source: int, target: int) -> list[int]:
        """Position indices of one shortest path ``source … target`` (inclusive); ``[]`` if the
        target cannot be reached. Ties go to the lowest direction index (deterministic)."""
        d = self.distances[:, target]
        if d[source] >= UNREACHABLE:
            return []
        path = [int(source)]
        while path[-1] != target:
            nb = self.neighbours[path[-1]]
            nb = nb[nb >= 0]
            path.append(int(nb[np.argmin(d[nb])]))
        return path


@lru_cache(maxsize=32)
def grid_graph(scene: Scene) -> GridGraph:
    """The (cached) :class:`GridGraph` of a scene; scenes are immutable and hash by identity."""
    return GridGraph(scene)
