"""Greedy viewpoint set cover: a small set of poses from which every object becomes "seen".

Thesis 6.4.1, stage 1. A viewpoint is a pose (position, heading). Starting from a
:class:`GraphState` (empty for a fresh plan, or the episode's current GSSG when re-planning), the
greedy step takes the pose whose view adds the most soft visibility to the objects still below
the "seen" threshold (0.8), integrating it by the env's own rule (eq. 15, α = 0.9, first
sighting ``V = v``), until every object has ``V ≥ 0.8``.

Gain of a pose = Σ over visible objects of ``min(V', 0.8) − min(V, 0.8)``: visibility beyond the
threshold is worth nothing, so the gain is exactly the progress towards "every object seen"
(the classic capped objective of greedy submodular cover) and is 0 once a pose can add nothing.
The credit rule of the state's ``visibility_update`` mode is respected (``once_per_pose``: a
visited pose no longer raises V; ``once_per_position``: an object is credited once per
position), so the cover is valid for the env it is planned for.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sb3_essgg.envs.graph_state import GraphState
from sb3_essgg.scenes.scene import N_HEADINGS, Scene

#: Gains below this are treated as zero (float noise; a view that adds < 1e-9 of V is useless).
MIN_GAIN = 1e-9


@dataclass(frozen=True)
class Cover:
    """Result of :func:`greedy_cover`.

    Attributes:
        poses: (K,) int64 chosen pose indices, in greedy order.
        gains: (K,) float64 capped visibility gain of each pick when it was picked.
        complete: every object reaches ``V ≥ threshold`` after integrating all poses.
        state: the GraphState after integrating the start state and all chosen poses.
    """

    poses: np.ndarray
    gains: np.ndarray
    complete: bool
    state: GraphState

    def __len__(self) -> int:
        return int(self.poses.shape[0])


@lru_cache(maxsize=32)
def _entry_poses(scene: Scene) -> np.ndarray:
    """(M,) int64 pose index of each CSR visibility entry of the scene (read-only)."""
    out = np.repeat(np.arange(scene.n_poses, dtype=np.int64), np.diff(scene.vis_indptr))
    out.setflags(write=False)
    return out


def pose_gains(state: GraphState) -> np.ndarray:
    """(4P,) float64 capped visibility gain of integrating each pose into ``state`` next.

    Vectorised over all poses; equals ``Σ min(V', thr) − min(V, thr)`` with ``V'`` what
    :meth:`GraphState.integrate` would produce for that single pose.
    """
    scene, cfg = state.scene, state.config
    objs = scene.vis_objects.astype(np.int64)
    vals = scene.vis_values
    poses = _entry_poses(scene)
    V = state.V[objs]
    known = state.known[objs]
    if state.mode == "every_step":
        credit = known
    elif state.mode == "once_per_pose":
        credit = known & ~state.visited_poses[poses]
    else:
        credit = known & ~state.credited[poses // N_HEADINGS, objs]
    new_v = np.where(known, V, vals)  # first sighting: V = v; known without credit: unchanged
    new_v = np.where(credit, 1.0 - (1.0 - V) * (1.0 - cfg.alpha * vals), new_v)
    thr = cfg.seen_threshold
    gain = np.minimum(new_v, thr) - np.minimum(V, thr)
    return np.bincount(poses, weights=gain, minlength=scene.n_poses)


def greedy_cover(state: GraphState, allowed: np.ndarray | None = None,
                 max_size: int | None = None) -> Cover:
    """Greedy viewpoint set cover from ``state`` (not modified; a copy is integrated).

    Args:
        state: start GSSG (e.g. ``GraphState(scene)`` for an empty one).
        allowed: optional (4P,) bool mask of candidate poses (e.g. the agent's connected
            component, or excluding the pose it stands on).
        max_size: stop after this many picks (default: no limit but the number of poses).

    Each pose is picked at most once. Stops when every object is seen (``complete=True``) or no
    allowed pose adds anything (``complete=False``).
    """
    sim = state.copy()
    scene, thr = state.scene, state.config.seen_threshold
    mask = np.ones(scene.n_poses, dtype=bool) if allowed is None else np.array(allowed, bool)
    if mask.shape != (scene.n_poses,):
        raise ValueError(f"allowed has shape {mask.shape}, expected ({scene.n_poses},)")
    limit = scene.n_poses if max_size is None else int(max_size)
    picks: list[int] = []
    gains: list[float] = []
    while not np.all(sim.V >= thr) and len(picks) < limit:
        g = np.where(mask, pose_gains(sim), -1.0)
        best = int(np.argmax(g))  # ties: lowest pose index (deterministic)
        if g[best] < MIN_GAIN:
            break
        picks.append(best)
        gains.append(float(g[best]))
        mask[best] = False
        sim.integrate(best)
    return Cover(np.asarray(picks, dtype=np.int64), np.asarray(gains, dtype=np.float64),
                 bool(np.all(sim.V >= thr)), sim)

