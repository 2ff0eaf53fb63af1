"""The immutable :class:`Scene` and its on-disk format (``*.scene.npz``, version 1).

A scene is one AI2-THOR room reduced to what the environment, the renderer, the expert and the
metrics need, as NumPy arrays (no JSON parsing while stepping):

* objects — the ground-truth graph nodes, in a fixed order ``0 … N-1``;
* relations — the ground-truth edges between nodes (edges to AI2-THOR's pseudo-object ``Wall``,
  which is not a node, are dropped by the converter and only counted);
* the reachable grid — positions on a 0.25 m grid the agent can stand on;
* per pose — the objects AI2-THOR reported visible from it, with their soft visibility ``v``
  (thesis eq. 13–14), stored as a CSR table over pose indices.

Poses: position index ``p`` (row of ``grid_xz``) and heading index ``k`` (heading ``90·k`` degrees,
AI2-THOR yaw: 0 looks along +z, 90 along +x) give the pose index ``p * 4 + k``.
"""

from __future__ import annotations

import hashlib
import json
import math
import numbers
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from sb3_essgg.io import NpzSchema, atomic_savez

FORMAT_VERSION = 1
N_HEADINGS = 4
HEADING_STEP_DEG = 90

_DATA = resources.files("sb3_essgg.scenes") / "data"


def _vocabulary(filename: str) -> tuple[str, ...]:
    """Names ordered by their index in a shipped ``{name: index}`` JSON file."""
    table: dict[str, int] = json.loads((_DATA / filename).read_text())
    return tuple(sorted(table, key=table.__getitem__))


#: Object type names; ``Scene.object_types`` indexes this (64 types, 58 occur in the kitchens).
OBJECT_TYPES: tuple[str, ...] = _vocabulary("object_types.json")
#: Relation names (alphabetical); ``Scene.edge_types`` indexes this.
RELATION_TYPES: tuple[str, ...] = _vocabulary("relation_types.json")

# field name -> (dtype kind(s), ndim); shapes are cross-checked in Scene.__post_init__.
_FIELDS: dict[str, tuple[str, int]] = {
    "format_version": ("i", 0),
    "name": ("U", 0),
    "grid_size": ("f", 0),
    "n_dropped_wall_edges": ("i", 0),
    "object_ids": ("U", 1),
    "object_types": ("i", 1),
    "positions": ("f", 2),
    "aabb_center": ("f", 2),
    "aabb_size": ("f", 2),
    "parent": ("i", 1),
    "flags": ("b", 2),
    "edges": ("i", 2),
    "edge_types": ("i", 1),
    "grid_xz": ("f", 2),
    "vis_indptr": ("i", 1),
    "vis_objects": ("i", 1),
    "vis_values": ("f", 1),
}
#: Columns of ``Scene.flags`` (AI2-THOR boolean object properties kept for renderers/builders).
FLAG_NAMES: tuple[str, ...] = ("receptacle", "openable", "isOpen", "pickupable", "moveable")


class SceneFormatError(ValueError):
    """A scene file is missing, truncated, corrupt, of another version, or inconsistent."""


SCENE_SCHEMA = NpzSchema(
    "scene file", FORMAT_VERSION, _FIELDS, SceneFormatError,
    regenerate="regenerate it with python -m sb3_essgg.scenes.pipeline.convert",
    finite=("grid_size", "positions", "aabb_center", "aabb_size", "grid_xz", "vis_values"))


def _freeze(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Scene:
    """One room: ground-truth objects and relations, reachable grid and per-pose visibility.

    All arrays are read-only. ``N`` objects, ``E`` relations, ``P`` reachable positions,
    ``4P`` poses, ``M`` (pose, object) visibility entries.

    Attributes:
        name: scene name, e.g. ``"FloorPlan1"``.
        object_ids: (N,) str, AI2-THOR objectIds (commas replaced by dots).
        object_types: (N,) int16, index into :data:`OBJECT_TYPES`.
        positions: (N, 3) float32, object position x, y, z in metres (AI2-THOR world frame).
        aabb_center, aabb_size: (N, 3) float32, axis-aligned bounding box centre / extent (m).
        parent: (N,) int16, node index of the object's first parent receptacle, -1 if none.
        flags: (N, len(FLAG_NAMES)) bool, see :data:`FLAG_NAMES`.
        edges: (E, 2) int16, ``[source, target]`` node indices of each GT relation.
        edge_types: (E,) int8, index into :data:`RELATION_TYPES`.
        grid_xz: (P, 2) float32, reachable positions (x, z) in metres.
        grid_size: grid spacing in metres (0.25).
        vis_indptr: (4P + 1,) int32, CSR row pointers over pose indices.
        vis_objects: (M,) int16, visible node index per entry.
        vis_values: (M,) float64, soft visibility v ∈ (0, 1] per entry.
        n_dropped_wall_edges: how many source relations targeted the non-node ``Wall``.
        source: the file the scene was loaded from (``None`` if built in memory).
    """

    name: str
    object_ids: np.ndarray
    object_types: np.ndarray
    positions: np.ndarray
    aabb_center: np.ndarray
    aabb_size: np.ndarray
    parent: np.ndarray
    flags: np.ndarray
    edges: np.ndarray
    edge_types: np.ndarray
    grid_xz: np.ndarray
    vis_indptr: np.ndarray
    vis_objects: np.ndarray
    vis_values: np.ndarray
    grid_size: float = 0.25
    n_dropped_wall_edges: int = 0
    source: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        for name in _FIELDS:
            value = getattr(self, name, None)
            if isinstance(value, np.ndarray):
                object.__setattr__(self, name, _freeze(value))
        n, e, p = self.n_objects, self.n_edges, self.n_positions
        where = self.source or self.name

        def check(ok: bool, fieldname: str, expected: str, got: str = "") -> None:
            if not ok:
                raise SceneFormatError(f"scene {where!r}: field {fieldname!r}: expected "
                                       f"{expected}" + (f", got {got}" if got else ""))

        g = self.grid_size
        check(isinstance(g, numbers.Real) and math.isfinite(g) and g > 0, "grid_size",
              "a positive number of metres", repr(g))
        check(n >= 1, "object_ids", "at least one object", "none")
        check(p >= 1, "grid_xz", "at least one reachable position", "none")
        for f in ("positions", "aabb_center", "aabb_size", "grid_xz", "vis_values"):
            a = getattr(self, f)
            bad = int(np.count_nonzero(~np.isfinite(a)))
            check(bad == 0, f, "finite numbers", f"{bad} NaN or infinite values")
        for f in ("positions", "aabb_center", "aabb_size"):
            check(getattr(self, f).shape == (n, 3), f, f"shape ({n}, 3)")
        for f in ("object_types", "parent"):
            check(getattr(self, f).shape == (n,), f, f"shape ({n},)")
        check(self.flags.shape == (n, len(FLAG_NAMES)), "flags", f"shape ({n}, {len(FLAG_NAMES)})")
        negative = np.flatnonzero(np.any(self.aabb_size < 0, axis=1))
        check(negative.size == 0, "aabb_size", "non-negative box sizes (m)",
              f"{negative.size} negative, e.g. object {self.object_ids[negative[:1]].tolist()} "
              f"{self.aabb_size[negative[:1]].tolist()}")
        check(len(set(self.object_ids.tolist())) == n, "object_ids", "unique ids")
        check(
            bool(np.all((self.object_types >= 0) & (self.object_types < len(OBJECT_TYPES)))),
            "object_types", f"values in [0, {len(OBJECT_TYPES)})",
        )
        check(bool(np.all((self.parent >= -1) & (self.parent < n))), "parent",
              f"values in [-1, {n})")
        check(self.edges.shape == (e, 2), "edges", f"shape ({e}, 2)")
        check(bool(np.all((self.edges >= 0) & (self.edges < n))), "edges", f"node indices < {n}")
        check(
            bool(np.all((self.edge_types >= 0) & (self.edge_types < len(RELATION_TYPES)))),
            "edge_types", f"values in [0, {len(RELATION_TYPES)})",
        )
        check(self.grid_xz.ndim == 2 and self.grid_xz.shape[1] == 2, "grid_xz", "shape (P, 2)")
        off = np.abs(self.grid_xz / g - np.rint(self.grid_xz / g)) > 1e-3
        check(not off.any(), "grid_xz", f"positions on the {g} m grid",
              f"{int(off.any(axis=1).sum())} off it, e.g. {self.grid_xz[off.any(axis=1)][:1]}")
        check(self.vis_indptr.shape == (N_HEADINGS * p + 1,), "vis_indptr", f"shape ({4 * p + 1},)")
        m = self.vis_objects.shape[0]
        check(
            self.vis_indptr[0] == 0 and self.vis_indptr[-1] == m
            and bool(np.all(np.diff(self.vis_indptr) >= 0)),
            "vis_indptr", f"non-decreasing from 0 to {m}",
        )
        check(self.vis_values.shape == (m,), "vis_values", f"shape ({m},)")
        check(bool(np.all((self.vis_objects >= 0) & (self.vis_objects < n))), "vis_objects",
              f"node indices < {n}")
        check(bool(np.all((self.vis_values > 0) & (self.vis_values <= 1))), "vis_values",
              "values in (0, 1]")
        check(len(self._cell_to_position) == p, "grid_xz", "distinct grid positions")

    # -- sizes ---------------------------------------------------------------------------------
    @property
    def n_objects(self) -> int:
        return int(self.object_ids.shape[0])

    @property
    def n_edges(self) -> int:
        return int(self.edges.shape[0])

    @property
    def n_positions(self) -> int:
        return int(self.grid_xz.shape[0])

    @property
    def n_poses(self) -> int:
        return N_HEADINGS * self.n_positions

    # -- grid and poses ------------------------------------------------------------------------
    def cell(self, x: float, z: float) -> tuple[int, int]:
        """Integer grid cell of a position in metres."""
        return int(round(x / self.grid_size)), int(round(z / self.grid_size))

    @cached_property
    def _cell_to_position(self) -> dict[tuple[int, int], int]:
        return {self.cell(float(x), float(z)): i for i, (x, z) in enumerate(self.grid_xz)}

    def position_index(self, x: float, z: float) -> int:
        """Row of ``grid_xz`` for a position (m), or -1 if it is not reachable."""
        return self._cell_to_position.get(self.cell(x, z), -1)

    def position_index_of_cell(self, cell: tuple[int, int]) -> int:
        """Row of ``grid_xz`` for an integer grid cell, or -1 if it is not reachable."""
        return self._cell_to_position.get(cell, -1)

    @staticmethod
    def heading_index(heading_deg: float) -> int:
        """0–3 for headings 0/90/180/270 degrees (any multiple of 90, modulo 360)."""
        h = float(heading_deg) % 360.0
        k = int(round(h / HEADING_STEP_DEG))
        if abs(h - k * HEADING_STEP_DEG) > 1e-6:
            raise ValueError(f"heading {heading_deg!r} is not a multiple of {HEADING_STEP_DEG}°")
        return k % N_HEADINGS

    def pose_index(self, x: float, z: float, heading_deg: float) -> int:
        """Pose index ``p * 4 + k``; raises ValueError if the position is not reachable."""
        p = self.position_index(x, z)
        if p < 0:
            raise ValueError(
                f"scene {self.name!r}: position (x={x}, z={z}) is not reachable; reachable x "
                f"∈ [{self.grid_xz[:, 0].min()}, {self.grid_xz[:, 0].max()}], z ∈ "
                f"[{self.grid_xz[:, 1].min()}, {self.grid_xz[:, 1].max()}] on a "
                f"{self.grid_size} m grid"
            )
        return p * N_HEADINGS + self.heading_index(heading_deg)

    @cached_property
    def _poses(self) -> tuple[tuple[float, float, int], ...]:
        return tuple((float(x), float(z), k * HEADING_STEP_DEG)
                     for x, z in self.grid_xz for k in range(N_HEADINGS))

    def pose(self, pose_index: int) -> tuple[float, float, int]:
        """(x, z, heading_deg) of a pose index."""
        return self._poses[int(pose_index)]

    def visible(self, pose_index: int) -> tuple[np.ndarray, np.ndarray]:
        """Objects visible from a pose: ``(node indices (K,) int16, v (K,) float64)`` views."""
        a, b = self.vis_indptr[pose_index], self.vis_indptr[pose_index + 1]
        return self.vis_objects[a:b], self.vis_values[a:b]

    @cached_property
    def _pose_edges(self) -> dict[int, np.ndarray]:
        return {}

    def pose_edges(self, pose_index: int) -> np.ndarray:
        """GT relations whose two ends are both visible from a pose (the LSSG's edges):
        (K,) int64 edge indices, read-only, computed once per pose and scene."""
        cached = self._pose_edges.get(pose_index)
        if cached is None:
            objs, _ = self.visible(pose_index)
            vis = np.zeros(self.n_objects, dtype=bool)
            vis[objs] = True
            cached = np.flatnonzero(vis[self.edges[:, 0]] & vis[self.edges[:, 1]])
            cached.setflags(write=False)
            self._pose_edges[pose_index] = cached
        return cached

    # -- geometry ------------------------------------------------------------------------------
    @cached_property
    def aabb_min(self) -> np.ndarray:
        """(N, 3) float, lower corner (x, y, z in m) of each object's axis-aligned box."""
        return _freeze(self.aabb_center - self.aabb_size / 2)

    @cached_property
    def aabb_max(self) -> np.ndarray:
        """(N, 3) float, upper corner (x, y, z in m) of each object's axis-aligned box."""
        return _freeze(self.aabb_center + self.aabb_size / 2)

    @cached_property
    def fingerprint(self) -> str:
        """SHA-256 of the scene's arrays: equal for equal content, whatever file it came from
        (caches of derived data, e.g. renders, key on it, so a replaced file is not stale)."""
        digest = hashlib.sha256()
        for key, value in sorted(self.to_arrays().items()):
            digest.update(key.encode())
            digest.update(np.ascontiguousarray(value).tobytes())
        return digest.hexdigest()

    # -- (de)serialisation ---------------------------------------------------------------------
    def to_arrays(self) -> dict[str, np.ndarray]:
        """The arrays written to a ``.scene.npz`` file (see :func:`save_scene`)."""
        out = {k: getattr(self, k) for k in _FIELDS if k != "format_version"}
        out["name"] = np.array(self.name)
        out["grid_size"] = np.array(self.grid_size, dtype=np.float64)
        out["n_dropped_wall_edges"] = np.array(self.n_dropped_wall_edges, dtype=np.int64)
        out["format_version"] = np.array(FORMAT_VERSION, dtype=np.int64)
        return out


def save_scene(scene: Scene, path: str | Path) -> Path:
    """Write a scene atomically (:func:`sb3_essgg.io.atomic_savez`)."""
    return atomic_savez(path, scene.to_arrays())


def read_scene_file(path: str | Path) -> Scene:
    """Load and validate one ``.scene.npz`` file; errors name the file and the field."""
    arrays = SCENE_SCHEMA.load(path)
    kwargs = {k: arrays[k] for k in _FIELDS if k != "format_version"}
    kwargs["name"] = str(arrays["name"])
    kwargs["grid_size"] = float(arrays["grid_size"])
    kwargs["n_dropped_wall_edges"] = int(arrays["n_dropped_wall_edges"])
    return Scene(source=str(path), **kwargs)
