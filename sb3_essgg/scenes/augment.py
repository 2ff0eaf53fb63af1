"""More training kitchens without new data: a scene under the 8 symmetries of its grid (D4).

A symmetry ``g`` is ``r`` quarter turns (``(x, z) → (z, −x)`` each, which maps heading index
``k`` to ``k + 1``) after an optional mirror ``(x, z) → (−x, z)`` (heading ``k → −k``). It maps
the reachable 0.25 m grid onto itself exactly (grid coordinates are multiples of 0.25), so the
transformed scene is a physically consistent kitchen: object positions and box centres are
transformed, box extents swap x / z under an odd number of turns, and the per-pose visibility
table is re-indexed: what AI2-THOR recorded from pose (p, k) is what the transformed scene shows
from (g(p), g(k)). Relations are kept: none of :data:`~sb3_essgg.scenes.scene.RELATION_TYPES`
depends on left / right or on a compass direction, so a mirror leaves every relation true.

Under a mirror the agent's actions map too: MoveLeft ↔ MoveRight, RotateLeft ↔ RotateRight
(:func:`transform_action`); rotations keep the actions. Training uses
:func:`~sb3_essgg.scenes.catalog.augmented_scene_paths`, which refuses the test kitchens; the
test kitchens' symmetries are an evaluation split only (``test-d4``,
:func:`~sb3_essgg.scenes.catalog.symmetric_scene_paths`): layouts never trained on,
on which a policy that learned the training kitchens' orientation ("turn left first") fails.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sb3_essgg.scenes.scene import (
    N_HEADINGS,
    RELATION_TYPES,
    Scene,
    read_scene_file,
    save_scene,
)

#: The 8 symmetries as (mirror, quarter_turns); (False, 0) is the identity.
D4: tuple[tuple[bool, int], ...] = tuple((m, r) for m in (False, True) for r in range(4))
#: Relations that a mirror or rotation would change (checked on import: none do).
DIRECTIONAL_RELATIONS = ("left_of", "right_of", "in_front_of", "behind", "north_of", "south_of",
                         "east_of", "west_of")
if set(DIRECTIONAL_RELATIONS) & set(RELATION_TYPES):
    raise ImportError(f"RELATION_TYPES {RELATION_TYPES} holds a direction-dependent relation; "
                      "sb3_essgg.scenes.augment would have to transform it")


def symmetry_tag(mirror: bool, turns: int) -> str:
    """Suffix naming a symmetry, e.g. ``"m1r3"``."""
    return f"m{int(mirror)}r{int(turns) % 4}"


def transform_xz(x: np.ndarray, z: np.ndarray, mirror: bool, turns: int
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Apply the symmetry to world coordinates (any shape, metres or cells)."""
    if mirror:
        x = -x
    for _ in range(int(turns) % 4):
        x, z = z, -x
    return x, z


def transform_heading(k: np.ndarray | int, mirror: bool, turns: int) -> np.ndarray | int:
    """Heading index 0–3 (0° looks along +z, 90° along +x) after the symmetry."""
    return ((-k if mirror else k) + int(turns)) % N_HEADINGS


def transform_action(action: np.ndarray, mirror: bool) -> np.ndarray:
    """``(move, rotate)`` that does in the transformed scene what ``action`` does in the
    original: under a mirror MoveLeft (3) ↔ MoveRight (4) and RotateLeft (1) ↔ RotateRight (2)."""
    a = np.array(action, dtype=np.int64).copy()
    if mirror:
        a[..., 0] = np.array([0, 1, 2, 4, 3])[a[..., 0]]
        a[..., 1] = np.array([0, 2, 1])[a[..., 1]]
    return a


def transform_scene(scene: Scene, mirror: bool, turns: int) -> Scene:
    """The scene under one symmetry, named ``"<name>@<tag>"`` (the identity returns it)."""
    turns = int(turns) % 4
    if not mirror and turns == 0:
        return scene
    px, pz = transform_xz(scene.positions[:, 0], scene.positions[:, 2], mirror, turns)
    positions = np.stack([px, scene.positions[:, 1], pz], axis=1).astype(np.float32)
    cx, cz = transform_xz(scene.aabb_center[:, 0], scene.aabb_center[:, 2], mirror, turns)
    centers = np.stack([cx, scene.aabb_center[:, 1], cz], axis=1).astype(np.float32)
    sizes = scene.aabb_size[:, [2, 1, 0]] if turns % 2 else scene.aabb_size
    gx, gz = transform_xz(scene.grid_xz[:, 0].astype(np.float64),
                          scene.grid_xz[:, 1].astype(np.float64), mirror, turns)
    grid = np.stack([gx, gz], axis=1).astype(np.float32) + 0.0  # + 0.0: no negative zeros
    # New pose index of each old pose: the position keeps its row, the heading is mapped.
    p = np.repeat(np.arange(scene.n_positions), N_HEADINGS)
    k = np.tile(np.arange(N_HEADINGS), scene.n_positions)
    new_pose = p * N_HEADINGS + transform_heading(k, mirror, turns)
    old_of_new = np.empty_like(new_pose)
    old_of_new[new_pose] = np.arange(len(new_pose))
    counts = np.diff(scene.vis_indptr)[old_of_new]
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(scene.vis_indptr.dtype)
    take = np.concatenate([np.arange(scene.vis_indptr[o], scene.vis_indptr[o + 1])
                           for o in old_of_new]).astype(np.int64)
    return Scene(
        name=f"{scene.name}@{symmetry_tag(mirror, turns)}",
        object_ids=scene.object_ids, object_types=scene.object_types, positions=positions,
        aabb_center=centers, aabb_size=np.ascontiguousarray(sizes), parent=scene.parent,
        flags=scene.flags, edges=scene.edges, edge_types=scene.edge_types, grid_xz=grid,
        vis_indptr=indptr, vis_objects=scene.vis_objects[take],
        vis_values=scene.vis_values[take], grid_size=scene.grid_size,
        n_dropped_wall_edges=scene.n_dropped_wall_edges,
    )


def _cache_dir() -> Path:
    root = os.environ.get("ESSGG_CACHE_DIR") or Path.home() / ".cache" / "sb3_essgg"
    return Path(root) / "augmented"


def symmetric_variant_paths(scenes: Sequence[Scene], out_dir: str | os.PathLike | None = None
                            ) -> list[str]:
    """Every scene of ``scenes`` under all 8 symmetries as ``.scene.npz`` files and their
    paths, each kitchen's original first. A file is named by its kitchen, symmetry and the
    scene's content (:attr:`~sb3_essgg.scenes.scene.Scene.fingerprint`, file or in-memory
    scene alike), written once and checked on every later use: a file that is unreadable or
    is not the transform of this scene (stale, built by other code, or replaced) is rebuilt
    with a warning naming it. By split name:
    :func:`sb3_essgg.scenes.catalog.symmetric_scene_paths` (evaluation, the ``test-d4``
    split) and :func:`~sb3_essgg.scenes.catalog.augmented_scene_paths` (training, refuses the
    test kitchens)."""
    out = Path(out_dir) if out_dir is not None else _cache_dir()
    out.mkdir(parents=True, exist_ok=True)
    paths: list[str] = []
    for scene in scenes:
        digest = scene.fingerprint[:10]
        for mirror, turns in D4:
            if not mirror and turns == 0:
                paths.append(scene.source or scene.name)
                continue
            path = out / f"{scene.name}@{symmetry_tag(mirror, turns)}_{digest}.scene.npz"
            variant = transform_scene(scene, mirror, turns)
            stale = _stale_variant(path, variant)
            if stale is not None:
                if path.exists():
                    warnings.warn(f"augmented scene file {str(path)!r} {stale}; rebuilding it",
                                  stacklevel=2)
                save_scene(variant, path)
            paths.append(str(path))
    return paths


def _stale_variant(path: Path, variant: Scene) -> str | None:
    """Why the file at ``path`` is not ``variant`` (None when it is)."""
    if not path.is_file():
        return "is missing"
    try:
        stored = read_scene_file(path)
    except ValueError as exc:
        return f"is unreadable ({exc})"
    if stored.fingerprint != variant.fingerprint:
        return (f"is not the {variant.name} transform of its source scene (stale: built "
                "from another scene or by other code)")
    return None
