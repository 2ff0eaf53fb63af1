"""An egocentric top-down memory map of what the agent has observed, for small exploring policies.

:class:`ExplorerObservation` wraps ``ESSGG-v0`` (the rl-zoo ``env_wrapper`` of the explorers;
``gym.make("ESSGG-Explorer-v0")`` builds the wrapped env, :func:`make_explorer_env`) and
replaces its padded-graph observation by two arrays built **only from the agent's own
observations**: its pose (``obs["pose"]``), whether its last move succeeded
(``info["move_success"]``), the action it took and its GSSG (``obs["gssg_*"]``: the objects it
has seen, at their observed positions, with their aggregated visibility V). Nothing is read from
the scene's hidden data (reachable grid, visibility tables, object list); a test checks that the
map is unchanged when those are withheld.

The map is kept allocentric on the 0.25 m grid (cell = ``round(x / 0.25), round(z / 0.25)``)
and cut out around the agent, rotated so that "ahead" is up (row 0) and "right" is the last
column. The agent stands on the centre cell ``(R, R)``.

Observation ``Dict``:

* ``map`` — float32 (C, S, S), S = 2R + 1, values in [0, 1]; channels (:data:`MAP_CHANNELS`):

  0. ``visited`` — the agent has stood on the cell;
  1–4. ``looked_ahead``, ``looked_right``, ``looked_back``, ``looked_left`` — it has stood
     there facing that direction (relative to its heading now);
  5. ``blocked`` — a move onto the cell failed (the pose stayed the same);
  6. ``in_view`` — how often the cell lay in a view cone (90° FOV, ``view_depth`` cells),
     min(count, 4) / 4; a proxy for "looked at" that needs only the pose;
  7. ``seen_objects`` — GSSG objects with V ≥ 0.8 at the cell, min(count, 3) / 3;
  8. ``underseen_objects`` — GSSG objects with V < 0.8, Σ (1 − V / 0.8) clipped to 1.

  With ``free_space=True`` three channels follow (:data:`FREE_SPACE_CHANNELS`), from a
  floor-level range sensor over the same view cone — what a depth camera tells of the floor:

  9. ``seen_free`` — a cell the agent can stand on, seen along a line of sight over such cells;
  10. ``seen_blocked`` — the first cell it cannot stand on along such a line (wall, furniture);
  11. ``frontier`` — a seen-free cell next to a cell never seen either way: where the unseen
      part of the room begins.

* ``scalars`` — float32 (K,), K = 6 + 16 (:data:`SCALARS`): t / max_steps, GSSG nodes / 100,
  fraction of GSSG nodes seen, GSSG nodes under-seen / 20, last move succeeded, current pose
  visited before, then the last action one-hot (16 = 15 actions + START); with
  ``free_space=True`` one more before the one-hot: frontier cells / 20, clipped to 1.

The map channels 0–8 and the scalars without ``free_space`` use only the agent's own
observations; the range sensor reads the scene's floor cells (the geometry the renderer
draws), and only within the view cone, as a depth camera would.

With ``keep_graphs=True`` the env's own observation stays beside them (the padded graphs,
``last_action``, ``pose``): the input of a policy that reads both (the graph + map explorer,
:class:`~sb3_essgg.features.graph_map.GraphMapExtractor`).
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_essgg.envs.explorer_reward import env_name
from sb3_essgg.envs.motion import AHEAD, heading_of, move_target

MAP_CHANNELS = ("visited", "looked_ahead", "looked_right", "looked_back", "looked_left",
                "blocked", "in_view", "seen_objects", "underseen_objects")
SCALARS = ("t_frac", "gssg_nodes", "seen_frac", "underseen", "move_ok", "pose_revisit")
FREE_SPACE_CHANNELS = ("seen_free", "seen_blocked", "frontier")
N_LAST_ACTIONS = 16
#: The env's observation keys the wrapper reads.
NEEDED_KEYS = ("pose", "gssg_node_features", "gssg_node_mask", "last_action")
#: Half-size of the allocentric memory in cells (covers ±16 m from the start: every kitchen).
WORLD_RADIUS = 64
#: Metres a map or view cone needs to cover the largest shipped kitchen from any cell of it:
#: FloorPlan9's objects span 9.25 m, FloorPlan7's reachable grid 7.5 m (FloorPlan13's 6.25 m);
#: rounded up. Bounds ``radius`` and ``view_depth`` (40 cells on the 0.25 m grid).
KITCHEN_SPAN_M = 10.0
#: Coarsest map cell accepted (m): the env moves 0.25 m a step.
MAX_GRID_SIZE = 1.0
SEEN = 0.8
_IN_VIEW_CAP, _SEEN_CAP = 4.0, 3.0


def _check_cells(name: str, value: Any, low: int, high: int, why: str) -> int:
    """``value`` as an int in [low, high], or a ValueError naming ``name``, the range and
    ``why`` it is bounded."""
    if (isinstance(value, bool) or not isinstance(value, numbers.Real)
            or not math.isfinite(value) or value != int(value)
            or not low <= int(value) <= high):
        raise ValueError(f"{name}={value!r}: expected a whole number of cells in "
                         f"[{low}, {high}] ({why})")
    return int(value)


def _ego_offsets(radius: int) -> np.ndarray:
    """(4, 2, S, S) int64: world cell offset (dx, dz) of each egocentric pixel per heading.

    Pixel (row, col): forward f = radius − row, right r = col − radius; offset = f·ahead +
    r·right with ahead = AHEAD[k] and right = AHEAD[k + 1] (MoveRight's direction).
    """
    idx = np.arange(2 * radius + 1)
    f = (radius - idx)[:, None]
    r = (idx - radius)[None, :]
    out = np.empty((4, 2, 2 * radius + 1, 2 * radius + 1), dtype=np.int64)
    for k in range(4):
        ax, az = AHEAD[k]
        rx, rz = AHEAD[(k + 1) % 4]
        out[k, 0] = f * ax + r * rx
        out[k, 1] = f * az + r * rz
    return out


def _sight_lines(cone: np.ndarray) -> np.ndarray:
    """(M, L, 2) int64: for each cone cell (forward, right), the cells a line of sight from the
    agent's cell passes before reaching it (sampled at 4 points a cell, rounded; padded with
    the agent's own cell (0, 0), which never blocks)."""
    lines = []
    for f, r in cone:
        n = 4 * max(abs(int(f)), abs(int(r)))
        pts = {(round(f * i / n), round(r * i / n)) for i in range(1, n)} if n else set()
        lines.append(sorted(pts - {(int(f), int(r)), (0, 0)}))
    width = max((len(line) for line in lines), default=0) or 1
    out = np.zeros((len(lines), width, 2), dtype=np.int64)
    for i, line in enumerate(lines):
        if line:
            out[i, :len(line)] = line
    return out


def _cone_offsets(depth: int) -> np.ndarray:
    """(M, 2) int64 (forward, right) cells of a 90° view cone up to ``depth`` cells ahead,
    the agent's own cell included."""
    cells = [(f, r) for f in range(depth + 1) for r in range(-f, f + 1)
             if f * f + r * r <= depth * depth]
    return np.array(cells, dtype=np.int64)


class ExplorerObservation(gym.ObservationWrapper):
    """Egocentric memory map + scalars instead of the padded graphs (see the module docstring).

    Args:
        env: an ``ESSGG-v0`` env (any wrapper around it).
        radius: R, the map is (C, 2R + 1, 2R + 1); 16 cells = ±4 m around the agent. At most
            :data:`KITCHEN_SPAN_M` (40 cells on the 0.25 m grid): a larger map shows only cells
            outside every kitchen.
        view_depth: depth of the ``in_view`` cone in cells (AI2-THOR's visibility distance is
            1.5 m = 6 cells); at most :data:`KITCHEN_SPAN_M`, like ``radius``.
        grid_size: the motion grid's spacing in metres (the env's 0.25 m step), in
            [``KITCHEN_SPAN_M / WORLD_RADIUS``, :data:`MAX_GRID_SIZE`]: finer cells would not
            fit the largest kitchen in the memory.
        keep_graphs: keep the env's observation keys beside ``map`` and ``scalars``.
        free_space: add the range sensor's channels and the frontier scalar (module
            docstring); off, the observation is the one of before.

    Bad arguments raise a ValueError naming the argument and its allowed range; an env without
    the observation keys it reads (:data:`NEEDED_KEYS`) or a ``max_steps`` a ValueError naming
    the wrapper and the env.

    The episode length cap for ``t / max_steps`` is the env's ``max_steps`` setting.
    """

    def __init__(self, env: gym.Env, radius: int = 16, view_depth: int = 6,
                 grid_size: float = 0.25, keep_graphs: bool = False,
                 free_space: bool = False) -> None:
        space = getattr(env, "observation_space", None)
        if not isinstance(env, gym.Env) or not isinstance(space, spaces.Dict):
            raise ValueError(f"ExplorerObservation needs an ESSGG-v0 env (a Dict observation "
                             f"with the keys {list(NEEDED_KEYS)}), got {env_name(env)} with a "
                             f"{type(space).__name__} observation space")
        super().__init__(env)
        self.keep_graphs, self.free_space = bool(keep_graphs), bool(free_space)
        finest = KITCHEN_SPAN_M / WORLD_RADIUS
        if (isinstance(grid_size, bool) or not isinstance(grid_size, numbers.Real)
                or not finest <= grid_size <= MAX_GRID_SIZE):
            raise ValueError(f"grid_size={grid_size!r}: expected the motion step in metres, in "
                             f"[{finest:g}, {MAX_GRID_SIZE:g}] (ESSGG-v0 moves 0.25 m; finer "
                             f"cells would not fit a {KITCHEN_SPAN_M:g} m kitchen in the "
                             f"{WORLD_RADIUS}-cell memory)")
        self.grid_size = float(grid_size)
        cap = min(WORLD_RADIUS, math.ceil(KITCHEN_SPAN_M / self.grid_size))
        why = (f"{cap} cells of {self.grid_size:g} m cover the largest kitchen, "
               f"{KITCHEN_SPAN_M:g} m, from any cell of it")
        self.radius = _check_cells("radius", radius, 1, cap, why)
        self.view_depth = _check_cells("view_depth", view_depth, 0, cap, why)
        for key in NEEDED_KEYS:
            if key not in space.spaces:
                raise ValueError(f"ExplorerObservation needs the observation key {key!r}; "
                                 f"the env {env_name(env)} has {sorted(space.spaces)}")
        if not isinstance(getattr(env.unwrapped, "max_steps", None), numbers.Integral):
            raise ValueError(f"ExplorerObservation needs the env's step cap max_steps (an "
                             f"ESSGG-v0 setting); {env_name(env)} has none")
        self.max_steps = int(env.unwrapped.max_steps)
        s = 2 * self.radius + 1
        own = dict(env.observation_space.spaces) if self.keep_graphs else {}
        self._channels = len(MAP_CHANNELS) + len(FREE_SPACE_CHANNELS) * self.free_space
        self._n_scalars = len(SCALARS) + self.free_space
        self.observation_space = spaces.Dict({
            **own,
            "map": spaces.Box(0.0, 1.0, (self._channels, s, s), np.float32),
            "scalars": spaces.Box(0.0, 1.0, (self._n_scalars + N_LAST_ACTIONS,), np.float32),
        })
        self._ego = _ego_offsets(self.radius)
        self._cone = _cone_offsets(self.view_depth)
        self._lines = _sight_lines(self._cone)
        n = 2 * WORLD_RADIUS + 1
        # Allocentric memory: [visited, looked k=0..3 (world headings), blocked, in_view count,
        # seen free, seen blocked (the range sensor's)].
        self._mem = np.zeros((9, n, n), dtype=np.float32)
        self._floor = np.zeros((n, n), dtype=bool)  # the range sensor's floor cells
        self._origin = (0, 0)
        self._prev: tuple[tuple[int, int], int] | None = None
        self._move_ok, self._revisit, self._t = True, False, 0
        self._pending_action: np.ndarray | None = None

    # -- Gymnasium API ------------------------------------------------------------------------
    def reset(self, **kwargs: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._mem[:] = 0.0
        self._origin = self._cell(obs["pose"])
        if self.free_space:
            self._floor = self._floor_cells()
        self._prev = None
        self._move_ok, self._t = True, 0
        self._pending_action = None
        return self.observation(obs), info

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        self._pending_action = np.asarray(action).reshape(-1)
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._move_ok = bool(info.get("move_success", True))
        self._t += 1
        return self.observation(obs), reward, terminated, truncated, info

    # -- memory -------------------------------------------------------------------------------
    def _cell(self, pose: np.ndarray) -> tuple[int, int]:
        g = self.grid_size
        return int(round(float(pose[0]) / g)), int(round(float(pose[1]) / g))

    def _index(self, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Memory indices of world cells (…, 2); cells off the memory are refused."""
        ix = cells[..., 0] - self._origin[0] + WORLD_RADIUS
        iz = cells[..., 1] - self._origin[1] + WORLD_RADIUS
        return ix, iz

    def _memory_cells(self, xz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Memory indices (ix, iz) of positions ``xz`` (N, 2) in metres, and which lie in it."""
        cells = np.round(np.asarray(xz, dtype=np.float64) / self.grid_size).astype(np.int64)
        ix, iz = self._index(cells)
        return ix, iz, self._in_memory(ix, iz)

    def _ahead(self, ix: int, iz: int, heading: int, offsets: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        """Memory indices of the cells at (forward, right) ``offsets`` (…, 2) from the agent's
        cell (ix, iz) facing ``heading``."""
        ax, az = AHEAD[heading]
        rx, rz = AHEAD[(heading + 1) % 4]
        f, r = offsets[..., 0], offsets[..., 1]
        return ix + f * ax + r * rx, iz + f * az + r * rz

    def _in_memory(self, ix: np.ndarray, iz: np.ndarray) -> np.ndarray:
        n = 2 * WORLD_RADIUS
        return (ix >= 0) & (ix <= n) & (iz >= 0) & (iz <= n)

    def _record(self, cell: tuple[int, int], heading: int) -> None:
        """Fold the pose reached now (and a failed move before it) into the memory."""
        ix, iz = self._index(np.array(cell))
        if not self._in_memory(ix, iz):
            raise ValueError(f"agent cell {cell} is more than {WORLD_RADIUS} cells from the "
                             f"episode's start {self._origin}: enlarge WORLD_RADIUS")
        self._revisit = bool(self._mem[1 + heading, ix, iz])
        if self._prev is not None and self._pending_action is not None and not self._move_ok:
            (pcell, pheading), move = self._prev, int(self._pending_action[0])
            if move:
                bx, bz = self._index(np.array(move_target(pcell, pheading, move)))
                if self._in_memory(bx, bz):
                    self._mem[5, bx, bz] = 1.0
        self._mem[0, ix, iz] = 1.0
        self._mem[1 + heading, ix, iz] = 1.0
        cx, cz = self._ahead(ix, iz, heading, self._cone)
        ok = self._in_memory(cx, cz)
        np.add.at(self._mem[6], (cx[ok], cz[ok]), 1.0)
        if self.free_space:
            self._sense_floor(ix, iz, heading)
        self._prev = (cell, heading)

    def _floor_cells(self) -> np.ndarray:
        """The scene's floor cells (where the agent can stand) in the memory's frame: what the
        range sensor tells apart from obstacles."""
        floor = np.zeros_like(self._floor)
        ix, iz, ok = self._memory_cells(self.env.unwrapped.scene.grid_xz)
        floor[ix[ok], iz[ok]] = True
        return floor

    def _sense_floor(self, ix: int, iz: int, heading: int) -> None:
        """Mark the cone's cells seen free or seen blocked: those whose line of sight from the
        agent's cell crosses floor cells only."""
        n = 2 * WORLD_RADIUS

        def floor_at(offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                   np.ndarray]:
            x, z = self._ahead(ix, iz, heading, offsets)
            inside = self._in_memory(x, z)
            x, z = np.clip(x, 0, n), np.clip(z, 0, n)
            return self._floor[x, z] & inside, inside, x, z

        clear = floor_at(self._lines)[0].all(axis=1)
        here, inside, cx, cz = floor_at(self._cone)
        self._mem[7, cx[clear & here], cz[clear & here]] = 1.0
        self._mem[8, cx[clear & inside & ~here], cz[clear & inside & ~here]] = 1.0

    def _object_layers(self, obs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray]:
        """Seen / under-seen object layers of the allocentric memory from the GSSG, and V."""
        n = 2 * WORLD_RADIUS + 1
        seen = np.zeros((n, n), dtype=np.float32)
        under = np.zeros((n, n), dtype=np.float32)
        mask = np.asarray(obs["gssg_node_mask"]).astype(bool)
        feats = np.asarray(obs["gssg_node_features"])[mask]
        vis = feats[:, 3]
        if len(feats):
            ix, iz, ok = self._memory_cells(feats[:, [0, 2]])
            is_seen = vis >= SEEN
            np.add.at(seen, (ix[ok & is_seen], iz[ok & is_seen]), 1.0)
            np.add.at(under, (ix[ok & ~is_seen], iz[ok & ~is_seen]),
                      (1.0 - vis[ok & ~is_seen] / SEEN).astype(np.float32))
        return seen, under, vis

    def _frontier(self) -> np.ndarray:
        """Seen-free cells with a 4-neighbour seen neither free nor blocked (allocentric)."""
        free = self._mem[7] > 0
        unknown = ~(free | (self._mem[8] > 0))
        edge = np.zeros_like(free)
        edge[1:] |= unknown[:-1]
        edge[:-1] |= unknown[1:]
        edge[:, 1:] |= unknown[:, :-1]
        edge[:, :-1] |= unknown[:, 1:]
        return (free & edge).astype(np.float32)

    def observation(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        pose = np.asarray(obs["pose"])
        cell, heading = self._cell(pose), heading_of(pose[2], pose[3])
        self._record(cell, heading)
        seen, under, vis = self._object_layers(obs)
        ix, iz = self._index(np.array(cell))
        offx, offz = self._ego[heading]
        px, pz = ix + offx, iz + offz  # (S, S) memory indices of the egocentric pixels
        s = 2 * self.radius + 1
        out = np.zeros((self._channels, s, s), dtype=np.float32)
        ok = self._in_memory(px, pz)
        qx, qz = px[ok], pz[ok]
        out[0][ok] = self._mem[0, qx, qz]
        for j in range(4):  # relative heading j = world heading (heading + j) mod 4
            out[1 + j][ok] = self._mem[1 + (heading + j) % 4, qx, qz]
        out[5][ok] = self._mem[5, qx, qz]
        out[6][ok] = np.minimum(self._mem[6, qx, qz], _IN_VIEW_CAP) / _IN_VIEW_CAP
        out[7][ok] = np.minimum(seen[qx, qz], _SEEN_CAP) / _SEEN_CAP
        out[8][ok] = np.minimum(under[qx, qz], 1.0)
        n_nodes = len(vis)
        n_seen = int(np.count_nonzero(vis >= SEEN))
        scalars = np.zeros(self._n_scalars + N_LAST_ACTIONS, dtype=np.float32)
        scalars[:len(SCALARS)] = (
            min(self._t / self.max_steps, 1.0), min(n_nodes / 100.0, 1.0),
            n_seen / n_nodes if n_nodes else 0.0, min((n_nodes - n_seen) / 20.0, 1.0),
            float(self._move_ok), float(self._revisit),
        )
        if self.free_space:
            frontier = self._frontier()
            out[9][ok], out[10][ok] = self._mem[7, qx, qz], self._mem[8, qx, qz]
            out[11][ok] = frontier[qx, qz]
            scalars[len(SCALARS)] = min(frontier.sum() / 20.0, 1.0)
        scalars[self._n_scalars + int(obs["last_action"])] = 1.0
        own = obs if self.keep_graphs else {}
        return {**own, "map": out, "scalars": scalars}


def make_explorer_env(radius: int = 16, view_depth: int = 6, grid_size: float = 0.25,
                      free_space: bool = False, **env_kwargs: Any) -> gym.Env:
    """The registered ``ESSGG-Explorer-v0``: ``ESSGG-v0`` (``observe_rgb=False``; any of its
    kwargs) in an :class:`ExplorerObservation` with these wrapper kwargs — the observation
    layout of the explorers, so ``PPO.load(path, env=gym.make("ESSGG-Explorer-v0"))`` reads
    their checkpoints. The env's own reward is kept (``RecallReward`` is for training)."""
    from sb3_essgg.envs.essgg_env import ESSGGEnv

    return ExplorerObservation(ESSGGEnv(**{"observe_rgb": False, **env_kwargs}), radius,
                               view_depth, grid_size, free_space=free_space)
