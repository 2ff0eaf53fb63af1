"""Convert the recorded AI2-THOR kitchens (``FloorPlanN.json.gz``) into ``.scene.npz`` files.

Usage::

    python -m sb3_essgg.scenes.pipeline.convert --src ../shared/data/ai2thor-kitchens \
        --out sb3_essgg/scenes/data

Source format (see the data set's README): ``nodes`` (objects with raw AI2-THOR metadata),
``edges`` (``{source, target, relation}`` between object ids; about 5 % target the pseudo-id
``"Wall"``, which is not a node — these are dropped and counted in ``n_dropped_wall_edges``), and
``viewpoint_to_objects`` (key ``"{'x': X, 'z': Z}_HEADING"`` → list of ``{object_id: v}``).
"""

from __future__ import annotations

import argparse
import ast
import gzip
import json
import re
from collections.abc import Iterable
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sb3_essgg.scenes.scene import (
    FLAG_NAMES,
    N_HEADINGS,
    OBJECT_TYPES,
    RELATION_TYPES,
    Scene,
    SceneFormatError,
    save_scene,
)
from sb3_essgg.scripts import run_command

WALL_ID = "Wall"
GRID_SIZE = 0.25
_KEY = re.compile(r"^(\{.*\})_(-?\d+)$")


def parse_viewpoint_key(key: str) -> tuple[float, float, int]:
    """``"{'x': -1.0, 'z': 1.25}_90"`` → ``(-1.0, 1.25, 90)``."""
    m = _KEY.match(key)
    if m is None:
        raise ValueError(f"viewpoint key {key!r} is not of the form \"{{'x': X, 'z': Z}}_HEADING\"")
    pos = ast.literal_eval(m.group(1))
    if not isinstance(pos, dict) or set(pos) != {"x", "z"}:
        raise ValueError(f"viewpoint key {key!r}: expected a dict with keys 'x' and 'z'")
    return float(pos["x"]), float(pos["z"]), int(m.group(2)) % 360


def _error(where: str, fieldname: str, msg: str) -> SceneFormatError:
    return SceneFormatError(f"{where}: field {fieldname!r}: {msg}")


def _node_arrays(nodes: list[dict], index: dict[str, int], where: str) -> dict[str, np.ndarray]:
    """Per-node Scene fields of the N recorded nodes: ``object_types`` (N,), ``positions``,
    ``aabb_center``, ``aabb_size`` (N,3) metres, ``parent`` (N,) node index or -1, ``flags``
    (N, len(FLAG_NAMES))."""
    types = {t: i for i, t in enumerate(OBJECT_TYPES)}
    obj_types, positions, centers, sizes, parents, flags = [], [], [], [], [], []
    for i, n in enumerate(nodes):
        if n["name"] not in types:
            raise _error(where, f"nodes[{i}].name", f"unknown object type {n['name']!r}")
        props = n["properties"]
        box = props["axisAlignedBoundingBox"]
        obj_types.append(types[n["name"]])
        positions.append(n["position"])
        centers.append([box["center"][a] for a in "xyz"])
        sizes.append([box["size"][a] for a in "xyz"])
        # parentReceptacles still use AI2-THOR's comma ids; node ids use dots.
        first = (props.get("parentReceptacles") or [None])[0]
        parents.append(index.get(first.replace(",", "."), -1) if first else -1)
        flags.append([bool(props.get(f, False)) for f in FLAG_NAMES])
    return {
        "object_types": np.array(obj_types, dtype=np.int16),
        "positions": np.array(positions, dtype=np.float32).reshape(-1, 3),
        "aabb_center": np.array(centers, dtype=np.float32).reshape(-1, 3),
        "aabb_size": np.array(sizes, dtype=np.float32).reshape(-1, 3),
        "parent": np.array(parents, dtype=np.int16),
        "flags": np.array(flags, dtype=bool).reshape(-1, len(FLAG_NAMES)),
    }


def _edge_arrays(edges: list[dict], index: dict[str, int], where: str
                 ) -> tuple[np.ndarray, np.ndarray, int]:
    """``(edges (E,2) int16 node indices, edge_types (E,) int8, number of dropped Wall edges)``."""
    rels = {r: i for i, r in enumerate(RELATION_TYPES)}
    pairs, edge_types, n_wall = [], [], 0
    for j, e in enumerate(edges):
        if WALL_ID in (e["source"], e["target"]):
            n_wall += 1
            continue
        for end in ("source", "target"):
            if e[end] not in index:
                raise _error(where, f"edges[{j}].{end}", f"unknown object id {e[end]!r}")
        if e["relation"] not in rels:
            raise _error(where, f"edges[{j}].relation", f"unknown relation {e['relation']!r}")
        pairs.append([index[e["source"]], index[e["target"]]])
        edge_types.append(rels[e["relation"]])
    return (np.array(pairs, dtype=np.int16).reshape(-1, 2), np.array(edge_types, dtype=np.int8),
            n_wall)


def _visibility_csr(viewpoints: dict[str, list[dict]], index: dict[str, int], where: str
                    ) -> dict[str, np.ndarray]:
    """The recorded soft visibility as CSR over poses: ``grid_xz`` (P,2) sorted positions,
    ``vis_indptr`` (4P+1,), ``vis_objects`` / ``vis_values`` (M,); pose ``p·4 + k`` is position
    p at heading 90·k, and every position must have all four headings."""
    per_pose: dict[tuple[float, float, int], list[tuple[int, float]]] = {}
    for key, entries in viewpoints.items():
        x, z, h = parse_viewpoint_key(key)
        if h % 90:
            raise _error(where, "viewpoint_to_objects",
                         f"heading {h} in {key!r} is not a multiple of 90")
        seen = []
        for ent in entries:
            ((oid, v),) = ent.items()
            if oid not in index:
                raise _error(where, f"viewpoint_to_objects[{key!r}]", f"unknown object id {oid!r}")
            seen.append((index[oid], float(v)))
        per_pose[(x, z, h)] = seen
    grid = sorted({(x, z) for x, z, _ in per_pose})
    indptr, vis_obj, vis_val = [0], [], []
    for x, z in grid:
        for k in range(N_HEADINGS):
            if (x, z, 90 * k) not in per_pose:
                raise _error(where, "viewpoint_to_objects",
                             f"pose x={x} z={z} heading={90 * k} missing")
            entries = per_pose[(x, z, 90 * k)]
            vis_obj += [o for o, _ in entries]
            vis_val += [v for _, v in entries]
            indptr.append(len(vis_obj))
    return {
        "grid_xz": np.array(grid, dtype=np.float32).reshape(-1, 2),
        "vis_indptr": np.array(indptr, dtype=np.int32),
        "vis_objects": np.array(vis_obj, dtype=np.int16),
        "vis_values": np.array(vis_val, dtype=np.float64),
    }


def scene_from_record(name: str, record: dict, where: str = "") -> Scene:
    """Build a :class:`Scene` from one decoded source JSON object."""
    where = where or name
    for key in ("nodes", "edges", "viewpoint_to_objects"):
        if key not in record:
            raise _error(where, key, "missing")
    ids = [n["object_id"] for n in record["nodes"]]
    index = {oid: i for i, oid in enumerate(ids)}
    if len(index) != len(ids):
        raise _error(where, "nodes", "duplicate object_id")
    nodes = _node_arrays(record["nodes"], index, where)
    edges, edge_types, n_wall = _edge_arrays(record["edges"], index, where)
    visibility = _visibility_csr(record["viewpoint_to_objects"], index, where)
    return Scene(name=name, object_ids=np.array(ids), **nodes, edges=edges,
                 edge_types=edge_types, **visibility, grid_size=GRID_SIZE,
                 n_dropped_wall_edges=n_wall)


def convert_file(src: str | Path) -> Scene:
    """Read one ``FloorPlanN.json.gz`` and convert it."""
    src = Path(src)
    name = src.name.split(".")[0]
    try:
        with gzip.open(src, "rt") as fh:
            record = json.load(fh)
    except (OSError, EOFError, json.JSONDecodeError) as exc:
        raise SceneFormatError(f"{src}: cannot decode gzip JSON ({exc})") from exc
    return scene_from_record(name, record, where=str(src))


def convert_all(src_dir: str | Path, out_dir: str | Path, names: Iterable[str] | None = None
                ) -> list[Path]:
    """Convert every (or the named) ``*.json.gz`` in ``src_dir`` into ``out_dir``."""
    src_dir, out_dir = Path(src_dir), Path(out_dir)
    files = sorted(src_dir.glob("*.json.gz"))
    if names is not None:
        wanted = set(names)
        files = [f for f in files if f.name.split(".")[0] in wanted]
    if not files:
        raise FileNotFoundError(f"no *.json.gz scene files in {src_dir}")
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for f in tqdm(files, desc="converting scenes", unit="scene"):
        scene = convert_file(f)
        written.append(save_scene(scene, out_dir / f"{scene.name}.scene.npz"))
    return written


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--src", required=True, help="folder with FloorPlanN.json.gz files")
    parser.add_argument("--out", default=str(Path(__file__).parents[1] / "data"))
    parser.add_argument("--scenes", nargs="*", help="only these scene names")
    args = parser.parse_args(argv)
    for path in convert_all(args.src, args.out, args.scenes):
        print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    run_command(main)
