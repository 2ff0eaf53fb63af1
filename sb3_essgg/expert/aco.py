"""Visiting order of the viewpoints: Max–Min Ant System, with exact and local-search references.

Thesis 6.4.1, stage 2. The problem is an **open path with a fixed start**: node ``start`` (the
agent's current pose) comes first, every other node is visited once, and the path ends wherever
its last viewpoint is. The expert never has to come back, so a closed tour would pay for a
return leg it never walks, and starting anywhere but the agent would ignore the walk to the
first viewpoint. ``dist`` is a symmetric (n, n) matrix of env steps (BFS pose distances from
:mod:`sb3_essgg.expert.navigation`, not straight lines); lengths are in the same unit.

* :func:`aco_path` — MMAS (Stützle & Hoos 2000): ants build paths with probability
  ∝ τ^α·η^β (η = 1/d), only the best ant deposits (iteration-best, every 5th iteration the
  best-so-far), evaporation ρ, pheromone clipped to [τ_min, τ_max] with τ_max = 1/(ρ·L_best),
  and re-initialised to τ_max after a long stagnation. All ants step together (vectorised).
* :func:`held_karp_path` — exact bitmask dynamic programme, vectorised per subset size
  (n − 1 ≤ :data:`HELD_KARP_MAX` non-start nodes).
* :func:`local_search_path` — multi-start 2-opt + Or-opt, the reference for larger n.
* :func:`reference_path` — Held–Karp when it fits, else the local search.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import permutations

import numpy as np

#: Largest number of non-start nodes Held–Karp is used for (2^16·16 DP states).
HELD_KARP_MAX = 16


def path_length(dist: np.ndarray, path: np.ndarray | list[int]) -> float:
    """Length of an open path (sum of consecutive distances; no return leg)."""
    p = np.asarray(path, dtype=np.int64)
    return float(np.asarray(dist)[p[:-1], p[1:]].sum()) if len(p) > 1 else 0.0


def _check(dist: np.ndarray, start: int) -> np.ndarray:
    d = np.asarray(dist, dtype=np.float64)
    if d.ndim != 2 or d.shape[0] != d.shape[1] or d.shape[0] == 0:
        raise ValueError(f"dist must be a non-empty square matrix, got shape {d.shape}")
    if not 0 <= start < d.shape[0]:
        raise ValueError(f"start={start} outside 0 … {d.shape[0] - 1}")
    return d


def aco_path(dist: np.ndarray, start: int = 0, n_ants: int | None = None,
             n_iterations: int | None = None, alpha: float = 1.0, beta: float = 3.0,
             rho: float = 0.1, p_best: float = 0.05, stagnation: int = 50,
             seed: int | Sequence[int] | np.random.Generator | None = 0
             ) -> tuple[np.ndarray, float]:
    """Max–Min Ant System for the open path from ``start`` through all nodes.

    Args:
        dist: (n, n) symmetric distances (steps), zero diagonal.
        n_ants / n_iterations: defaults ``max(10, n)`` / ``max(200, 20·n)``.
        alpha, beta: exponents of pheromone τ and heuristic η = 1/d.
        rho: evaporation rate per iteration.
        p_best: MMAS probability that a converged colony rebuilds the best path (sets τ_min).
        stagnation: iterations without improvement before τ is reset to τ_max.
        seed: seed or Generator of the numpy RNG (deterministic for a given seed).

    Returns ``(path (n,) int64 starting with start, length)``.
    """
    d = _check(dist, start)
    n = d.shape[0]
    if n <= 2:
        path = np.array([start] + [i for i in range(n) if i != start], dtype=np.int64)
        return path, path_length(d, path)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    ants = max(10, n) if n_ants is None else int(n_ants)
    iters = max(200, 20 * n) if n_iterations is None else int(n_iterations)
    eta = 1.0 / np.maximum(d, 1e-3) ** beta  # distance 0 (two viewpoints, one pose): very close
    np.fill_diagonal(eta, 0.0)
    # Start from a nearest-neighbour path so τ_max has a sensible scale from the first iteration.
    best = _nearest_neighbour(d, start)
    best_len = path_length(d, best)
    root = p_best ** (1.0 / n)
    avg = n / 2.0

    def bounds(length: float) -> tuple[float, float]:
        t_max = 1.0 / (rho * max(length, 1e-9))
        return t_max, t_max * (1.0 - root) / ((avg - 1.0) * root)

    t_max, t_min = bounds(best_len)
    tau = np.full((n, n), t_max)
    since = 0
    for it in range(iters):
        paths = _construct_paths(tau**alpha * eta, start, ants, rng)
        lengths = d[paths[:, :-1], paths[:, 1:]].sum(axis=1)
        i_best = int(np.argmin(lengths))
        since += 1
        if lengths[i_best] < best_len - 1e-12:
            best, best_len, since = paths[i_best].copy(), float(lengths[i_best]), 0
            t_max, t_min = bounds(best_len)
        # Only one ant deposits: iteration-best, with the best-so-far every 5th iteration.
        dep, dep_len = (best, best_len) if it % 5 == 4 else (paths[i_best], lengths[i_best])
        _update_pheromone(tau, dep, float(dep_len), rho, t_min, t_max)
        if since >= stagnation:  # converged on a (maybe local) optimum: explore again
            tau[:] = t_max
            since = 0
    return np.asarray(best, dtype=np.int64), best_len


def _construct_paths(weight: np.ndarray, start: int, ants: int, rng: np.random.Generator
                     ) -> np.ndarray:
    """One MMAS construction step for all ants together: (ants, n) int64 open paths from
    ``start``, each next node drawn with probability ∝ ``weight[current, next]`` (τ^α·η^β,
    (n, n)) among the unvisited ones (one ``rng.random(ants)`` draw per step)."""
    n = weight.shape[0]
    rows = np.arange(ants)
    visited = np.zeros((ants, n), dtype=bool)
    visited[:, start] = True
    paths = np.empty((ants, n), dtype=np.int64)
    paths[:, 0] = start
    for step in range(1, n):
        w = np.where(visited, 0.0, weight[paths[:, step - 1]])
        cum = np.cumsum(w, axis=1)
        r = rng.random(ants) * cum[:, -1]
        nxt = np.minimum((cum <= r[:, None]).sum(axis=1), n - 1)
        # Float edge cases (r == total, or w all 0) could land on a visited node: take
        # the first unvisited node instead.
        bad = visited[rows, nxt]
        if bad.any():
            nxt[bad] = np.argmax(~visited[bad], axis=1)
        paths[:, step] = nxt
        visited[rows, nxt] = True
    return paths


def _update_pheromone(tau: np.ndarray, path: np.ndarray, length: float, rho: float,
                      t_min: float, t_max: float) -> None:
    """In place on ``tau`` (n, n): evaporate by ``rho``, deposit ``1/length`` on both
    directions of each edge of the depositing ant's ``path`` (n,), clip to [t_min, t_max]."""
    tau *= 1.0 - rho
    a, b = path[:-1], path[1:]
    tau[a, b] += 1.0 / max(length, 1e-9)
    tau[b, a] = tau[a, b]
    np.clip(tau, t_min, t_max, out=tau)


def _nearest_neighbour(d: np.ndarray, start: int) -> np.ndarray:
    n = d.shape[0]
    path, left = [start], set(range(n)) - {start}
    while left:
        cand = sorted(left)
        nxt = cand[int(np.argmin(d[path[-1], cand]))]
        path.append(nxt)
        left.remove(nxt)
    return np.asarray(path, dtype=np.int64)


def held_karp_path(dist: np.ndarray, start: int = 0) -> tuple[np.ndarray, float]:
    """Exact shortest open path from ``start`` through all nodes (bitmask DP).

    ``dp[S, j]`` = shortest path from ``start`` through exactly the non-start nodes in ``S``,
    ending at ``j ∈ S``. Subsets are processed by size, all of one size in one numpy step.
    Memory and time grow as 2^m·m² for m = n − 1 non-start nodes; refused above
    :data:`HELD_KARP_MAX`.
    """
    d = _check(dist, start)
    n = d.shape[0]
    others = np.array([i for i in range(n) if i != start], dtype=np.int64)
    m = len(others)
    if m > HELD_KARP_MAX:
        raise ValueError(f"Held–Karp on {m} non-start nodes (> {HELD_KARP_MAX}): use "
                         "local_search_path")
    if m == 0:
        return np.array([start], dtype=np.int64), 0.0
    sub = d[np.ix_(others, others)]  # (m, m)
    full = 1 << m
    dp = np.full((full, m), np.inf)
    parent = np.full((full, m), -1, dtype=np.int64)
    bit = 1 << np.arange(m)
    dp[bit, np.arange(m)] = d[start, others]
    popcount = np.array([bin(s).count("1") for s in range(full)])
    for size in range(1, m):
        masks = np.flatnonzero(popcount == size)
        # cand[s, j, k] = dp[mask_s, j] + sub[j, k]: extend the path ending at j by node k.
        cand = dp[masks][:, :, None] + sub[None, :, :]
        j_best = np.argmin(cand, axis=1)  # (L, m) best predecessor per new end k
        val = np.take_along_axis(cand, j_best[:, None, :], axis=1)[:, 0, :]
        in_mask = (masks[:, None] & bit[None, :]) != 0
        val[in_mask] = np.inf  # k must be new
        flat = ((masks[:, None] | bit[None, :]) * m + np.arange(m)[None, :]).ravel()
        v, jb = val.ravel(), j_best.ravel()
        keep = np.isfinite(v)
        flat, v, jb = flat[keep], v[keep], jb[keep]
        # Each (new subset, end) is reached from several subsets: keep the minimum per key.
        order = np.lexsort((v, flat))
        flat, v, jb = flat[order], v[order], jb[order]
        first = np.r_[True, flat[1:] != flat[:-1]]
        dp.reshape(-1)[flat[first]] = v[first]
        parent.reshape(-1)[flat[first]] = jb[first]
    last = int(np.argmin(dp[full - 1]))
    length = float(dp[full - 1, last])
    seq, mask, j = [], full - 1, last
    while j >= 0:
        seq.append(j)
        pj = int(parent[mask, j])
        mask ^= 1 << j
        j = pj
    path = np.concatenate([[start], others[np.asarray(seq[::-1], dtype=np.int64)]])
    return path.astype(np.int64), length


def brute_force_path(dist: np.ndarray, start: int = 0) -> tuple[np.ndarray, float]:
    """Exact by enumeration (n ≤ 9): the oracle the tests check Held–Karp against."""
    d = _check(dist, start)
    others = [i for i in range(d.shape[0]) if i != start]
    if len(others) > 8:
        raise ValueError("brute force is for at most 8 non-start nodes")
    best, best_len = None, np.inf
    for perm in permutations(others):
        p = [start, *perm]
        length = path_length(d, p)
        if length < best_len:
            best, best_len = p, length
    return np.asarray(best, dtype=np.int64), float(best_len)


def _improve(d: np.ndarray, path: np.ndarray) -> np.ndarray:
    """2-opt and Or-opt (segments of 1–3, either direction) moves on an open path with a fixed
    first node, first improvement, until no move shortens it."""
    p = list(path)
    n = len(p)

    def dd(a: int, b: int | None) -> float:
        return 0.0 if b is None else d[a, b]

    improved = True
    while improved:
        improved = False
        # 2-opt: reverse p[i..j]; the edge after j vanishes if j is the end of the path.
        for i in range(1, n - 1):
            for j in range(i + 1, n):
                nxt = p[j + 1] if j + 1 < n else None
                delta = (d[p[i - 1], p[j]] + dd(p[i], nxt)
                         - d[p[i - 1], p[i]] - dd(p[j], nxt))
                if delta < -1e-9:
                    p[i:j + 1] = p[i:j + 1][::-1]
                    improved = True
        # Or-opt: move segment p[i..i+k-1] elsewhere, maybe reversed; all insertions of one
        # segment are scored together as an array of candidate paths.
        for k in (1, 2, 3):
            for i in range(1, n - k + 1):
                seg = p[i:i + k]
                rest = p[:i] + p[i + k:]
                cands = np.array([rest[:pos] + s + rest[pos:]
                                  for pos in range(1, len(rest) + 1) for s in (seg, seg[::-1])])
                lengths = d[cands[:, :-1], cands[:, 1:]].sum(axis=1)
                c = int(np.argmin(lengths))
                if lengths[c] < path_length(d, p) - 1e-9:
                    p, improved = cands[c].tolist(), True
    return np.asarray(p, dtype=np.int64)


def local_search_path(dist: np.ndarray, start: int = 0, restarts: int = 30,
                      seed: int | None = 0) -> tuple[np.ndarray, float]:
    """Best of nearest-neighbour + ``restarts`` random paths, each improved by 2-opt/Or-opt."""
    d = _check(dist, start)
    rng = np.random.default_rng(seed)
    others = np.array([i for i in range(d.shape[0]) if i != start], dtype=np.int64)
    starts = [_nearest_neighbour(d, start)]
    starts += [np.concatenate([[start], rng.permutation(others)]) for _ in range(restarts)]
    best, best_len = None, np.inf
    for s in starts:
        p = _improve(d, s)
        length = path_length(d, p)
        if length < best_len - 1e-12:
            best, best_len = p, length
    return best, float(best_len)


def reference_path(dist: np.ndarray, start: int = 0) -> tuple[np.ndarray, float, str]:
    """``(path, length, method)``: Held–Karp (``"exact"``) if it fits, else ``"local_search"``."""
    if np.asarray(dist).shape[0] - 1 <= HELD_KARP_MAX:
        return (*held_karp_path(dist, start), "exact")
    return (*local_search_path(dist, start), "local_search")
