"""Episode memory of the ESSGG task: the global semantic scene graph (GSSG) and the score S_t.

This is the environment's semantics without Gymnasium around it, so the expert can simulate
futures on a :meth:`GraphState.copy`. Thesis references: soft-visibility integration eq. 15,
"seen" threshold 0.8 (section 6.3.2), score eq. 17–19, Node Recall eq. 20.

Integration of the view at a pose (the LSSG) into the GSSG:

* an object seen for the first time enters the GSSG with ``V = v``;
* a known object is updated ``V ← 1 − (1 − V)(1 − α·v)`` (eq. 15), which is monotone;
* a relation enters the GSSG the first time both of its ends are visible in one view;
* ``diversity`` counts distinct (object, view-cell) pairs, view-cell = pose (x, z, heading).

``visibility_update`` decides when eq. 15 is applied to an already known object:

* ``"every_step"`` — on every observation, as in the thesis (so re-observing the same view, e.g.
  spinning in place, keeps raising V: the loophole of section 7.5);
* ``"once_per_pose"`` — only on the first visit of a pose in the episode;
* ``"once_per_position"`` — strict: each object is credited at most once per grid position,
  whatever the heading.
"""

from __future__ import annotations

import copy as _copy
import math
import numbers
from dataclasses import dataclass, fields

import numpy as np

from sb3_essgg.scenes.scene import N_HEADINGS, Scene

VISIBILITY_MODES = ("every_step", "once_per_pose", "once_per_position")


def finite(name: str, value: object) -> float:
    """``value`` as a float if it is a finite real number (not a bool or a string), else a
    ``ValueError`` naming the argument ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{name}={value!r}: expected a finite number")
    return float(value)


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the score S_t (eq. 18–19). Defaults: thesis / Li et al. values, ρ = 0.014.
    Each must be a finite number, ``alpha`` in [0, 1], ``seen_threshold`` in (0, 1]; anything
    else is a ``ValueError`` naming the field (as the env's argument)."""

    lambda_node: float = 0.1
    lambda_p: float = 0.5
    lambda_d: float = 0.001
    step_penalty: float = 0.014  # ρ, per step
    alpha: float = 0.9  # eq. 15 weight of a new observation
    seen_threshold: float = 0.8  # V ≥ this counts as "seen" (eq. 20)

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, finite(f.name, getattr(self, f.name)))
        if not 0.0 <= self.alpha <= 1.0:
            raise ValueError(f"alpha={self.alpha!r}: expected a weight in [0, 1] (eq. 15)")
        if not 0.0 < self.seen_threshold <= 1.0:
            raise ValueError(f"seen_threshold={self.seen_threshold!r}: expected (0, 1]")


class GraphState:
    """GSSG, visit bookkeeping and score of one episode in one scene.

    Arrays (``N`` scene objects, ``E`` GT relations; all indexed by scene node / edge index):
        V: (N,) float64 aggregated soft visibility, 0 for objects not yet in the GSSG.
        known: (N,) bool, object is a GSSG node.
        edge_known: (E,) bool, relation is a GSSG edge.
        node_order: scene node index of each GSSG slot, in order of first sighting.
        edge_order: scene edge index of each GSSG edge, in order of first sighting.
    """

    def __init__(self, scene: Scene, config: RewardConfig = RewardConfig(),
                 visibility_update: str = "every_step") -> None:
        if visibility_update not in VISIBILITY_MODES:
            raise ValueError(
                f"visibility_update={visibility_update!r}: expected one of {VISIBILITY_MODES}"
            )
        self.scene = scene
        self.config = config
        self.mode = visibility_update
        n = scene.n_objects
        self.V = np.zeros(n, dtype=np.float64)
        self.known = np.zeros(n, dtype=bool)
        self.slot = np.full(n, -1, dtype=np.int64)
        self.edge_known = np.zeros(scene.n_edges, dtype=bool)
        self.node_order: list[int] = []
        self.edge_order: list[int] = []
        self.visited_poses = np.zeros(scene.n_poses, dtype=bool)
        self.credited = (np.zeros((scene.n_positions, n), dtype=bool)
                         if visibility_update == "once_per_position" else None)
        self.diversity = 0
        self.n_seen = 0
        self.t = 0

    # -- integration ---------------------------------------------------------------------------
    def integrate(self, pose_index: int) -> None:
        """Fold the view from a pose into the GSSG (see the module docstring for the rules)."""
        objs, vals = self.scene.visible(pose_index)
        first_visit = not self.visited_poses[pose_index]
        if first_visit:
            self.visited_poses[pose_index] = True
            self.diversity += len(objs)  # every (object, pose) pair here is new
        if len(objs) == 0:
            return
        objs = objs.astype(np.int64)
        new = ~self.known[objs]
        if self.mode == "every_step":
            credit = ~new
        elif self.mode == "once_per_pose":
            credit = ~new & first_visit
        else:
            p = pose_index // N_HEADINGS
            credit = ~new & ~self.credited[p, objs]
            self.credited[p, objs] = True
        a = self.config.alpha
        upd = objs[credit]
        self.V[upd] = 1.0 - (1.0 - self.V[upd]) * (1.0 - a * vals[credit])
        fresh = objs[new]
        if len(fresh):
            self.V[fresh] = vals[new]
            self.known[fresh] = True
            self.slot[fresh] = np.arange(len(self.node_order), len(self.node_order) + len(fresh))
            self.node_order.extend(fresh.tolist())
        edges = self.scene.pose_edges(pose_index)
        new_edges = edges[~self.edge_known[edges]]
        if len(new_edges):
            self.edge_known[new_edges] = True
            self.edge_order.extend(new_edges.tolist())
        self.n_seen = int(np.count_nonzero(self.V >= self.config.seen_threshold))

    def advance(self, pose_index: int) -> None:
        """One env step: the clock ticks, then the view at the new pose is integrated."""
        self.t += 1
        self.integrate(pose_index)

    # -- metrics and score ---------------------------------------------------------------------
    @property
    def node_recall(self) -> float:
        """R_node: fraction of the scene's GT objects with V ≥ threshold (eq. 20)."""
        return self.n_seen / self.scene.n_objects

    @property
    def edge_recall(self) -> float:
        """R_edge: fraction of the scene's GT relations present in the GSSG."""
        return len(self.edge_order) / self.scene.n_edges if self.scene.n_edges else 1.0

    @property
    def node_precision(self) -> float:
        """P_node: mean V over GSSG nodes (0 while the GSSG is empty)."""
        # V is 0 off the GSSG, so the mean over its nodes is the sum over all objects ÷ nodes
        return float(self.V.sum()) / len(self.node_order) if self.node_order else 0.0

    def score(self) -> float:
        """S_t = λ_node(R_node + λ_p P_node) + R_edge + λ_p P_edge + λ_d·diversity − ρ·t."""
        c = self.config
        p_edge = 1.0  # relations come from ground truth: edge precision is always 1
        sim = (c.lambda_node * (self.node_recall + c.lambda_p * self.node_precision)
               + self.edge_recall + c.lambda_p * p_edge)
        return sim + c.lambda_d * self.diversity - c.step_penalty * self.t

    def seen_mask(self) -> np.ndarray:
        """(N,) bool, objects with V ≥ threshold."""
        return self.V >= self.config.seen_threshold

    def copy(self) -> GraphState:
        """An independent copy (shares only the read-only scene)."""
        new = _copy.copy(self)
        for name in ("V", "known", "slot", "edge_known", "visited_poses"):
            setattr(new, name, getattr(self, name).copy())
        new.credited = None if self.credited is None else self.credited.copy()
        new.node_order = list(self.node_order)
        new.edge_order = list(self.edge_order)
        return new
