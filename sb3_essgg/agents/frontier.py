"""A no-learning frontier explorer that uses only what the agent itself observes.

Information rule: the agent reads nothing but the observation dict the env returns — ``pose``
(x, z, sin, cos of the heading), ``last_action``, the GSSG arrays (node type, position x, y, z,
aggregated visibility V) and the LSSG arrays (objects of the current view with their v) — plus
its own memory of the episode. It never touches the env or the scene (reachable grid,
visibility tables, object list, GT relations). Fixed, documented constants of the task are used
as parameters: the 0.25 m grid, the motion rule of :mod:`sb3_essgg.envs.motion`, the eq. 15
weight α = 0.9 and the 0.8 "seen" threshold, AI2-THOR's 90° field of view and its agent /
camera heights (0.9 / 1.5 m).

Memory per episode:

* **visited cells** (known free), the **poses looked from**, and **blocked cells**: a move after
  which the pose did not change marks its target cell (cell + direction of the move relative to
  the heading before the step) as blocked;
* **coverage** of every grid cell (reachable or not), ``cov[cell] = max`` over the poses looked
  from of ``w(d)`` if the cell lies in that pose's 90° view wedge within ``radius`` m at
  horizontal distance d, where ``w(d)`` is the typical soft visibility at d (eq. 13 with the
  σ and median centre estimated below);
* **objects** of the GSSG (slots are stable within an episode), their V, and for each the
  distances (3-D, from the agent at ``agent_height``) and v of every LSSG sighting: eq. 13 is
  a logistic in distance, so two sightings of one object give its steepness σ
  (median over objects, ``sigma_prior`` until then) and each object's centre
  ``c_o = mean(d + logit(v) / σ)``;
* the **re-credit rule**, inferred from the GSSG: when an object already in the GSSG is seen
  again from a pose (cell) it was seen from before, whether its V rose says whether repeated
  views of a pose (a position) count. Until observed, repeats are assumed not to count
  (the strict ``once_per_position`` behaviour).

Plan (every step, re-planned from scratch): breadth-first search over poses (cell, heading)
with the env's step model — one step = an optional move (Ahead/Back/Left/Right, 0.25 m relative
to the heading) then an optional ±90° rotation, (Pass, Pass) excluded. A move into a visited
cell goes there; a move into a blocked cell is never planned (it would only waste the step, or
re-look in place); a move into an unknown cell reaches a *frontier* pose, which is a search
leaf (nothing is known beyond it). Each reached pose q with
path length ``cost(q)`` (steps) gets the value of the view it would observe:

* ``explore(q) = ρ · Σ_cells max(0, w(d) − cov)`` over its wedge, ρ = (GSSG nodes + 1) /
  (Σ cov + 1) the object density observed so far (expected new V mass);
* ``objects(q) = Σ_o p_vis · g_o`` over GSSG objects with V < 0.8 that lie in its field of
  view (±45° horizontally and vertically from the camera) and whose view there would be
  credited (by the inferred rule): ``g_o = 1`` if ``1 − (1 − V)(1 − α v̂) ≥ 0.8`` with
  ``v̂ = σ-logistic(c_o − d)``, else the fraction of the remaining gap that view closes times
  ``partial_weight``; ``p_vis`` = ``p_visible``;
* a frontier pose's value is multiplied by the observed success rate of moves into unknown
  cells ((successes + 1) / (tries + 2)).

The agent takes the first step of the path to the pose with the largest
``(explore_weight · explore + objects) / cost``; ties go to a random order drawn from
(seed, step, pose), or to breadth-first order without a seed.

Stop rule, precisely: the action is Stop (0, 0) (a) at the step whose number (1-based) equals
``budget`` — so an episode lasts at most ``budget`` steps, the last one being Stop, which, like
every step, observes its pose — or (b) when no reachable pose has a value above ``min_value``
(nothing unexplored is reachable). With ``budget=None`` only (b) and the env's ``max_steps``
end an episode.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from sb3_essgg.agents.random_walk import batch_state
from sb3_essgg.envs.motion import AHEAD, MOVE_OFFSET, ROTATE_DELTA, heading_of, move_target

GRID = 0.25  # m per cell
ALPHA, SEEN = 0.9, 0.8  # eq. 15 weight and the "seen" threshold
_MAP = 192  # coverage map side in cells (48 m), centred on the episode's first cell
_STEP_ACTIONS = [(m, r) for m in range(5) for r in range(3) if (m, r) != (0, 0)]
_MAX_NODES = 128


def _logistic(x: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-np.clip(x, -30, 30)))


@dataclass
class _Memory:
    """What one env's agent remembers of its current episode (cells are integer grid coords)."""

    origin: tuple[int, int]
    steps: int = 0
    visited: dict[tuple[int, int], int] = field(default_factory=dict)  # cell -> local index
    looked: set[tuple[tuple[int, int], int]] = field(default_factory=set)
    blocked: set[tuple[int, int]] = field(default_factory=set)
    unknown_tries: int = 0
    unknown_ok: int = 0
    prev: tuple[tuple[int, int], int, int] | None = None  # cell, heading, move of the last step
    cov: np.ndarray = field(default_factory=lambda: np.zeros((_MAP, _MAP)))
    slot_of: dict[tuple, int] = field(default_factory=dict)
    V: np.ndarray = field(default_factory=lambda: np.zeros(_MAX_NODES))
    pos: np.ndarray = field(default_factory=lambda: np.zeros((_MAX_NODES, 3)))
    n_nodes: int = 0
    sightings: dict[int, list[tuple[float, float]]] = field(default_factory=dict)  # d3, logit v
    seen_at_cell: dict[int, set] = field(default_factory=dict)  # slot -> cells
    seen_at_pose: dict[int, set] = field(default_factory=dict)  # slot -> (cell, heading)
    repeat_pose_counts: bool | None = None
    repeat_cell_counts: bool | None = None
    sigma: float = 1.0  # eq. 13 steepness estimate (1/m)
    centres: np.ndarray = field(default_factory=lambda: np.full(_MAX_NODES, np.nan))
    c_med: float = 3.0  # median centre (m), for the typical v of an unseen object

    def grid_index(self, cx: np.ndarray, cz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ix = np.clip(cx - self.origin[0] + _MAP // 2, 0, _MAP - 1)
        iz = np.clip(cz - self.origin[1] + _MAP // 2, 0, _MAP - 1)
        return ix, iz


class FrontierExplorerAgent:
    """Frontier explorer over the agent's own observations (rule: module docstring).

    ``predict(observation, state=None, episode_start=None, deterministic=False)`` →
    ``(actions, state)`` as for :class:`~sb3_essgg.agents.RandomWalkAgent`: a single
    observation gives a (2,) int64 action, a VecEnv batch (n_envs, 2). The returned state is the
    number of steps taken in each env's episode, (n_envs,) int64; the map memory is kept inside
    the agent per env slot and cleared at ``episode_start`` (or when ``state`` is None).

    Args:
        budget: episode length in steps (the last one Stop); None = no budget.
        seed: seeds the tie-breaking order (None: breadth-first order).
        radius: view range (m) counted for coverage.
        explore_weight: weight of the unexplored-area value against under-seen objects.
        partial_weight: value of a view that raises an under-seen object without reaching 0.8.
        p_visible: assumed chance that a known object in the field of view is visible.
        min_value: Stop when no reachable pose is worth more than this (expected objects).
        sigma_prior: eq. 13 steepness (1/m) assumed until two sightings of one object give it.
        agent_height, camera_height: AI2-THOR's agent position (for v's distance) and eye (m).
    """

    name = "frontier"

    def __init__(self, budget: int | None = None, seed: int | None = None, radius: float = 5.0,
                 explore_weight: float = 1.0, partial_weight: float = 0.3,
                 p_visible: float = 0.85, min_value: float = 0.05, sigma_prior: float = 1.25,
                 agent_height: float = 0.9, camera_height: float = 1.5) -> None:
        if budget is not None and int(budget) < 1:
            raise ValueError(f"budget={budget!r}: expected a positive number of steps or None")
        if radius <= 0:
            raise ValueError(f"radius={radius!r}: expected > 0 m")
        self.budget = None if budget is None else int(budget)
        self.radius, self.explore_weight = float(radius), float(explore_weight)
        self.partial_weight, self.p_visible = float(partial_weight), float(p_visible)
        self.min_value, self.sigma_prior = float(min_value), float(sigma_prior)
        self.agent_height, self.camera_height = float(agent_height), float(camera_height)
        self.seed = None if seed is None else int(seed)
        self._memories: list[_Memory | None] = []
        # View wedge per heading: cell offsets (dx, dz) within radius and ±45°, their distance.
        r = int(np.ceil(self.radius / GRID))
        dx, dz = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1), indexing="ij")
        dist = np.hypot(dx, dz) * GRID
        self._wedges = []
        for h in range(4):
            fx, fz = AHEAD[h]
            along, across = dx * fx + dz * fz, dx * fz - dz * fx
            m = (along > 0) & (np.abs(across) <= along) & (dist <= self.radius)
            self._wedges.append((dx[m], dz[m], dist[m]))

    # -- SB3 interface ---------------------------------------------------------------------------
    def predict(self, observation: dict[str, np.ndarray], state: np.ndarray | None = None,
                episode_start: np.ndarray | None = None, deterministic: bool = False
                ) -> tuple[np.ndarray, np.ndarray]:
        """Actions for a single observation ((2,) int64) or a VecEnv batch ((n_envs, 2))."""
        batched, n, steps = batch_state(observation, state)
        if len(self._memories) != n:
            self._memories = [None] * n
        start = (np.ones(n, bool) if state is None or episode_start is None
                 else np.asarray(episode_start, dtype=bool).reshape(n))
        actions = np.zeros((n, 2), dtype=np.int64)
        for i in range(n):
            obs = {k: (np.asarray(v)[i] if batched else np.asarray(v))
                   for k, v in observation.items()}
            if start[i] or self._memories[i] is None:
                steps[i] = 0
                self._memories[i] = None
            actions[i] = self._act(i, obs)
        return (actions if batched else actions[0]), steps + 1

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(budget={self.budget}, radius={self.radius}, "
                f"explore_weight={self.explore_weight})")

    # -- one env ----------------------------------------------------------------------------------
    def _act(self, i: int, obs: dict[str, np.ndarray]) -> np.ndarray:
        x, z, s, c = (float(v) for v in obs["pose"])
        cell, heading = (int(round(x / GRID)), int(round(z / GRID))), heading_of(s, c)
        mem = self._memories[i]
        if mem is None:
            mem = self._memories[i] = _Memory(origin=cell)
        self._observe(mem, cell, heading, obs)
        mem.steps += 1
        if self.budget is not None and mem.steps >= self.budget:
            return np.array([0, 0], dtype=np.int64)
        action = self._plan(mem, cell, heading)
        mem.prev = (cell, heading, int(action[0]))
        return action

    def _observe(self, mem: _Memory, cell: tuple[int, int], heading: int,
                 obs: dict[str, np.ndarray]) -> None:
        """Fold the new observation into the memory: motion outcome, coverage, objects."""
        if mem.prev is not None and mem.prev[2]:
            pcell, ph, move = mem.prev
            target = move_target(pcell, ph, move)
            unknown = target not in mem.visited and target not in mem.blocked
            mem.unknown_tries += unknown
            if cell == pcell:
                mem.blocked.add(target)
            else:
                mem.unknown_ok += unknown
        if cell not in mem.visited:
            mem.visited[cell] = len(mem.visited)
        mem.looked.add((cell, heading))
        self._update_objects(mem, cell, heading, obs)
        self._fit_visibility(mem)
        wx, wz, wd = self._wedges[heading]
        ix, iz = mem.grid_index(cell[0] + wx, cell[1] + wz)
        np.maximum.at(mem.cov, (ix, iz), self._typical_v(mem, wd))

    def _fit_visibility(self, mem: _Memory) -> None:
        """σ = median over objects with sightings at different distances of the slope of
        logit v against distance (eq. 13); then each object's centre and their median."""
        est = []
        for sights in mem.sightings.values():
            d, lg = np.array(sights).T
            if np.ptp(d) > 0.2:
                est.append(-np.polyfit(d, lg, 1)[0])
        est = [e for e in est if e > 0.05]
        mem.sigma = float(np.median(est)) if est else self.sigma_prior
        mem.centres[:] = np.nan
        for slot, sights in mem.sightings.items():
            d, lg = np.array(sights).T
            mem.centres[slot] = float(np.mean(d + lg / mem.sigma))
        known = mem.centres[~np.isnan(mem.centres)]
        mem.c_med = float(np.median(known)) if len(known) else 3.0

    def _typical_v(self, mem: _Memory, dist: np.ndarray) -> np.ndarray:
        """Soft visibility of a typical object at horizontal distance ``dist`` (m)."""
        return _logistic(mem.sigma * (mem.c_med - dist))

    def _update_objects(self, mem: _Memory, cell: tuple[int, int], heading: int,
                        obs: dict[str, np.ndarray]) -> None:
        k = int(np.asarray(obs["gssg_node_mask"]).sum())
        feats = np.asarray(obs["gssg_node_features"], dtype=np.float64)[:k]
        types = np.asarray(obs["gssg_node_types"])[:k]
        if k > _MAX_NODES:
            raise ValueError(f"GSSG has {k} nodes; FrontierExplorerAgent holds {_MAX_NODES}")
        old_v, old_n = mem.V.copy(), mem.n_nodes
        for slot in range(mem.n_nodes, k):
            key = (int(types[slot]), *np.round(feats[slot, :3] * 1000).astype(int).tolist())
            mem.slot_of[key] = slot
        mem.n_nodes = k
        mem.pos[:k], mem.V[:k] = feats[:, :3], feats[:, 3]
        kl = int(np.asarray(obs["lssg_node_mask"]).sum())
        lf = np.asarray(obs["lssg_node_features"], dtype=np.float64)[:kl]
        lt = np.asarray(obs["lssg_node_types"])[:kl]
        eye = np.array([cell[0] * GRID, self.agent_height, cell[1] * GRID])
        for j in range(kl):
            key = (int(lt[j]), *np.round(lf[j, :3] * 1000).astype(int).tolist())
            slot = mem.slot_of.get(key)
            if slot is None:
                continue
            v = float(np.clip(lf[j, 3], 1e-6, 1 - 1e-6))
            d3 = float(np.linalg.norm(lf[j, :3] - eye))
            mem.sightings.setdefault(slot, []).append((d3, float(np.log(v / (1 - v)))))
            cells, poses = mem.seen_at_cell.setdefault(slot, set()), mem.seen_at_pose.setdefault(
                slot, set())
            if slot < old_n and ALPHA * v * (1 - old_v[slot]) > 1e-4:
                rose = mem.V[slot] > old_v[slot] + 1e-6
                if (cell, heading) in poses:
                    mem.repeat_pose_counts = bool(rose)
                    if rose:
                        mem.repeat_cell_counts = True
                elif cell in cells:
                    mem.repeat_cell_counts = bool(rose)
            cells.add(cell)
            poses.add((cell, heading))

    # -- planning ---------------------------------------------------------------------------------
    def _search(self, mem: _Memory, cell: tuple[int, int], heading: int) -> dict:
        """BFS over poses: ``{pose: (cost, first_action, is_frontier)}``; the current pose is
        left out (staying needs a move known to fail, which is never planned)."""
        start = (cell, heading)
        best: dict = {}
        queue = deque([(start, 0, None)])
        seen = {start}
        while queue:
            (c, h), cost, first = queue.popleft()
            for m, r in _STEP_ACTIONS:
                nc, frontier = c, False
                if m:
                    dx, dz = AHEAD[(h + MOVE_OFFSET[m]) % 4]
                    t = (c[0] + dx, c[1] + dz)
                    if t in mem.blocked:
                        continue  # never plan a move known to fail
                    nc, frontier = t, t not in mem.visited
                q = (nc, (h + ROTATE_DELTA[r]) % 4)
                a = first if first is not None else (m, r)
                if q in seen:
                    continue
                seen.add(q)
                best[q] = (cost + 1, a, frontier)
                if not frontier:
                    queue.append((q, cost + 1, a))
        return best

    def _plan(self, mem: _Memory, cell: tuple[int, int], heading: int) -> np.ndarray:
        reached = self._search(mem, cell, heading)
        poses = list(reached)
        cx = np.array([p[0][0] for p in poses])
        cz = np.array([p[0][1] for p in poses])
        hd = np.array([p[1] for p in poses])
        cost = np.array([reached[p][0] for p in poses], dtype=np.float64)
        front = np.array([reached[p][2] for p in poses])
        value = self.explore_weight * self._explore_value(mem, cx, cz, hd)
        value += self._object_value(mem, poses, cx, cz, hd)
        p_free = (mem.unknown_ok + 1) / (mem.unknown_tries + 2)
        value = np.where(front, value * p_free, value)
        if value.max() <= self.min_value:
            return np.array([0, 0], dtype=np.int64)
        score = value / cost
        order = self._tie_order(mem, cell, heading, len(poses))
        best = int(order[np.argmax(score[order])])
        return np.array(reached[poses[best]][1], dtype=np.int64)

    def _tie_order(self, mem: _Memory, cell: tuple[int, int], heading: int, n: int
                   ) -> np.ndarray:
        """Order in which equal scores are broken: BFS order without a seed, else a
        permutation drawn from (seed, step, pose) — a function of the episode alone, so an
        env's actions do not depend on the other envs of a batch."""
        if self.seed is None:
            return np.arange(n)
        key = [self.seed, mem.steps, cell[0] - mem.origin[0] + _MAP,
               cell[1] - mem.origin[1] + _MAP, heading]
        return np.random.default_rng(key).permutation(n)

    def _explore_value(self, mem: _Memory, cx: np.ndarray, cz: np.ndarray, hd: np.ndarray
                       ) -> np.ndarray:
        out = np.zeros(len(cx))
        density = (mem.n_nodes + 1) / (mem.cov.sum() + 1)
        for h in range(4):
            sel = np.flatnonzero(hd == h)
            if not len(sel):
                continue
            wx, wz, wd = self._wedges[h]
            ix, iz = mem.grid_index(cx[sel, None] + wx[None], cz[sel, None] + wz[None])
            gain = np.maximum(0.0, self._typical_v(mem, wd)[None] - mem.cov[ix, iz])
            out[sel] = density * gain.sum(axis=1)
        return out

    def _object_value(self, mem: _Memory, poses: list, cx: np.ndarray, cz: np.ndarray,
                      hd: np.ndarray) -> np.ndarray:
        k = mem.n_nodes
        under = np.flatnonzero(mem.V[:k] < SEEN)
        sigma = mem.sigma
        cen = mem.centres[under]
        under, cen = under[~np.isnan(cen)], cen[~np.isnan(cen)]
        if not len(under):
            return np.zeros(len(cx))
        p = mem.pos[under]  # (K, 3)
        ox = p[None, :, 0] - cx[:, None] * GRID  # (C, K)
        oz = p[None, :, 2] - cz[:, None] * GRID
        fx = np.array([AHEAD[h][0] for h in hd])[:, None]
        fz = np.array([AHEAD[h][1] for h in hd])[:, None]
        along, across = ox * fx + oz * fz, ox * fz - oz * fx
        horiz = np.hypot(ox, oz)
        in_view = ((along > 0) & (np.abs(across) <= along)
                   & (np.abs(self.camera_height - p[None, :, 1]) <= np.maximum(horiz, 1e-9)))
        d3 = np.sqrt(horiz ** 2 + (p[None, :, 1] - self.agent_height) ** 2)
        v_hat = _logistic(sigma * (cen[None] - d3))
        # A view from a pose (cell) the object was already seen from counts only if the
        # inferred rule says repeats count; candidates are indexed by pose and by cell.
        credit = np.ones_like(in_view)
        by_pose = {pose: ci for ci, pose in enumerate(poses)}
        by_cell: dict[tuple[int, int], list[int]] = {}
        for ci, pose in enumerate(poses):
            by_cell.setdefault(pose[0], []).append(ci)
        for j, slot in enumerate(under):
            for c in mem.seen_at_cell.get(slot, ()):
                credit[by_cell.get(c, []), j] = bool(mem.repeat_cell_counts)
            for pose in mem.seen_at_pose.get(slot, ()):
                if pose in by_pose:
                    credit[by_pose[pose], j] = bool(mem.repeat_pose_counts)
        V = mem.V[under][None]
        new_v = 1 - (1 - V) * (1 - ALPHA * v_hat)
        gain = np.where(new_v >= SEEN, 1.0, self.partial_weight * (new_v - V) / (SEEN - V))
        return self.p_visible * (gain * in_view * credit).sum(axis=1)
