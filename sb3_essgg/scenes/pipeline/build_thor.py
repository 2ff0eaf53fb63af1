"""Build a ``.scene.npz`` (and optionally the RGB frames) from a live AI2-THOR.

Usage (needs the optional ``thor`` extra, i.e. ``ai2thor==5.0.0``, and a display or a GPU)::

    python -m sb3_essgg.scenes.pipeline.build_thor --scene FloorPlan20 --out DIR [--grid 0.25] \
        [--frames] [--resume]

It records the scene the way the shipped kitchens were recorded: every reachable position
(``GetReachablePositions``) × 4 headings, standing, horizon 0, ``Pass``; per pose the objects
AI2-THOR reports ``visible`` (large ``visibilityDistance``) with their ``distance`` → soft
visibility v (eq. 13–14), and the relations among them (:mod:`.relations`), unioned over all
poses. The Scene is built by :func:`.convert.scene_from_record` from a record in the raw
recordings' format, so both paths give the same Scene.

Progress is kept per pose in ``DIR/.SCENE.partial/`` (one atomically written file per pose),
so an interrupted run continues with ``--resume``; the outputs ``DIR/SCENE.scene.npz`` and
(``--frames``) ``DIR/SCENE.frames.npz`` are written atomically at the end. ``ai2thor`` is imported
only inside :func:`make_controller`; :func:`build_scene` takes any controller-like object (see
:class:`tests/thor_standin.py`'s ``RecordedController``, a test double).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from tqdm import tqdm

from sb3_essgg.io import atomic_savez, atomic_write_bytes
from sb3_essgg.scenes.pipeline.convert import GRID_SIZE, scene_from_record
from sb3_essgg.scenes.pipeline.relations import (
    THESIS_VISIBILITY,
    s_max_of,
    soft_visibility,
    union_relations,
)
from sb3_essgg.scenes.scene import FLAG_NAMES, N_HEADINGS, OBJECT_TYPES, Scene, save_scene
from sb3_essgg.scripts import run_command

#: Metadata kept per visible object: what the Scene, eq. 13–14 and the relation rules read.
_KEEP = ("objectId", "objectType", "position", "parentReceptacles", "salientMaterials", "distance",
         "visible", *FLAG_NAMES)


class ThorUnavailableError(RuntimeError):
    """``ai2thor`` is not installed, or its controller (Unity) could not start."""


def make_controller(scene: str, grid: float = GRID_SIZE, width: int = 300, height: int = 300,
                    field_of_view: float = 90.0, visibility_distance: float = 50.0,
                    cloud_rendering: bool = False) -> Any:
    """Start an ``ai2thor.controller.Controller`` like the one that recorded the kitchens.

    Args:
        scene: iTHOR scene name, e.g. ``"FloorPlan20"``.
        grid: ``gridSize`` (m). width, height: frame size (px). field_of_view: degrees.
        visibility_distance: metres; large, so that ``visible`` means "in frame, not occluded".
        cloud_rendering: use ``ai2thor.platform.CloudRendering`` (headless, needs Vulkan).
    """
    try:
        from ai2thor.controller import Controller  # lazy: optional dependency
    except ImportError as exc:
        raise ThorUnavailableError(
            "building scenes from AI2-THOR needs the optional 'thor' extra: "
            "pip install 'sb3-essgg[thor]' (ai2thor==5.0.0)") from exc
    kwargs: dict[str, Any] = dict(
        agentMode="default", scene=scene, gridSize=grid, snapToGrid=True, rotateStepDegrees=90,
        visibilityDistance=visibility_distance, width=width, height=height,
        fieldOfView=field_of_view, renderDepthImage=False, renderInstanceSegmentation=False)
    try:
        if cloud_rendering:
            from ai2thor.platform import CloudRendering
            kwargs["platform"] = CloudRendering
        return Controller(**kwargs)
    except Exception as exc:  # Unity download, display or GPU problems surface as many types
        raise ThorUnavailableError(
            f"the AI2-THOR controller could not start ({type(exc).__name__}: {exc}); it downloads "
            "its Unity build on first use and needs an X display, or a Vulkan-capable GPU with "
            "--cloud-rendering") from exc


@dataclass(frozen=True)
class BuildResult:
    """What :func:`build_scene` wrote."""

    scene: Scene
    scene_path: Path
    frames_path: Path | None
    failed_positions: tuple[tuple[float, float], ...]  # dropped: a Teleport there failed
    dropped_types: tuple[str, ...]  # object types outside OBJECT_TYPES (not nodes)


def _slim(obj: dict) -> dict:
    out = {k: obj.get(k) for k in _KEEP}
    box = obj["axisAlignedBoundingBox"]
    out["axisAlignedBoundingBox"] = {"center": dict(box["center"]), "size": dict(box["size"])}
    return out


def _check(event: Any, what: str) -> None:
    if not event.metadata.get("lastActionSuccess", True):
        raise RuntimeError(f"AI2-THOR {what} failed: {event.metadata.get('errorMessage', '')}")


class _Progress:
    """The per-pose progress folder ``DIR/.SCENE.partial``."""

    def __init__(self, out_dir: Path, scene: str, meta: dict, resume: bool) -> None:
        self.dir = out_dir / f".{scene}.partial"
        meta_path = self.dir / "meta.json"
        if self.dir.exists():
            if not resume:
                raise FileExistsError(f"{self.dir} holds the progress of an earlier run: pass "
                                      "--resume to continue it, or delete the folder")
            old = json.loads(meta_path.read_text()) if meta_path.is_file() else None
            if old != meta:
                raise ValueError(f"{self.dir} was made with other settings or another scene "
                                 f"state ({meta_path}); delete it to start over")
        else:
            self.dir.mkdir(parents=True)
            atomic_write_bytes(meta_path, json.dumps(meta).encode())

    def path(self, i: int, k: int, suffix: str = ".json") -> Path:
        return self.dir / f"pose_{i:05d}_{k}{suffix}"

    def load(self, i: int, k: int) -> dict | None:
        """A finished pose, or None (missing, or left unreadable by a crash: redo it)."""
        try:
            return json.loads(self.path(i, k).read_text())
        except (OSError, ValueError):
            return None


def _record_pose(controller: Any, position: dict, k: int, frame_path: Path | None,
                 what: str) -> dict[str, Any]:
    """Teleport to ``position`` at heading 90·k (standing, horizon 0), ``Pass``, and return the
    pose record: ``ok``, ``error`` and the slimmed ``objects`` reported visible. A failed
    Teleport gives ``{"ok": False, "error": …}``. With ``frame_path`` the RGB frame is encoded
    (format from the suffix) and written there first: the pose file, written after this
    returns, is what marks the pose as complete."""
    event = controller.step(action="Teleport", position=dict(position),
                            rotation={"x": 0.0, "y": float(90 * k), "z": 0.0},
                            horizon=0.0, standing=True, forceAction=True)
    if not event.metadata.get("lastActionSuccess", True):
        return {"ok": False, "error": str(event.metadata.get("errorMessage", ""))}
    event = controller.step(action="Pass")
    _check(event, "Pass")
    pose: dict[str, Any] = {"ok": True, "error": "",
                            "objects": [_slim(o) for o in event.metadata["objects"]
                                        if o.get("visible")]}
    if frame_path is not None:
        ok, buf = cv2.imencode(frame_path.suffix, np.ascontiguousarray(event.frame[..., ::-1]))
        if not ok:
            raise RuntimeError(f"could not encode the frame of pose {what}")
        atomic_write_bytes(frame_path, buf.tobytes())
    return pose


def build_scene(controller: Any, scene: str, out_dir: str | Path, grid: float = GRID_SIZE,
                frames: bool = False, resume: bool = False,
                vis_params: dict[str, float] | None = None, frame_format: str = "png",
                progress: bool = True) -> BuildResult:
    """Record ``scene`` through ``controller`` and write ``out_dir/SCENE.scene.npz``.

    Args:
        controller: an ``ai2thor`` Controller (already on ``scene``) or a stand-in.
        grid: grid spacing (m) of the reachable positions; the Scene format uses 0.25.
        frames: also write the RGB frame of every pose to ``out_dir/SCENE.frames.npz``.
        resume: continue from ``out_dir/.SCENE.partial`` (an error without it, if present).
        vis_params: eq. 13–14 ``sigma``/``c_base`` (default the thesis's 1.0 / 3.5 m; the shipped
            FloorPlan1–12 were recorded with 1.5 / 2.9 m).
        frame_format: "png" (lossless) or "jpg".
    """
    if abs(grid - GRID_SIZE) > 1e-9:
        raise ValueError(f"grid {grid} m: the Scene format (convert.scene_from_record) and "
                         f"ESSGG-v0 use a {GRID_SIZE} m grid")
    if frame_format not in ("png", "jpg"):
        raise ValueError(f"frame_format must be 'png' or 'jpg', not {frame_format!r}")
    vis = dict(THESIS_VISIBILITY, **(vis_params or {}))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    event = controller.step(action="GetReachablePositions")
    _check(event, "GetReachablePositions")
    positions = list(event.metadata["actionReturn"] or [])
    if not positions:
        raise RuntimeError(f"AI2-THOR reports no reachable positions in {scene!r}")
    grid_xz = [[round(float(p["x"]), 2), round(float(p["z"]), 2)] for p in positions]
    meta = {"scene": scene, "grid": grid, "frames": frames, "frame_format": frame_format,
            "positions": grid_xz, "vis_params": vis}
    prog = _Progress(out_dir, scene, meta, resume)

    todo = [(i, k) for i in range(len(positions)) for k in range(N_HEADINGS)]
    done = sum(prog.path(i, k).is_file() for i, k in todo)
    bar = tqdm(total=len(todo), initial=done, desc=f"recording {scene}", unit="pose",
               disable=not progress)
    try:
        for i, k in todo:
            if prog.load(i, k) is not None:
                continue
            frame_path = prog.path(i, k, f".{frame_format}") if frames else None
            pose = _record_pose(controller, positions[i], k, frame_path, f"{i}/{k}")
            atomic_write_bytes(prog.path(i, k), json.dumps(pose).encode())
            bar.update(1)
    except BaseException:
        print(f"\ninterrupted: progress kept in {prog.dir}; rerun with --resume", file=sys.stderr)
        raise
    finally:
        bar.close()
    return _assemble(scene, out_dir, prog, grid_xz, frames, frame_format, vis)


def _assemble(scene: str, out_dir: Path, prog: _Progress, grid_xz: list[list[float]],
              frames: bool, frame_format: str, vis: dict[str, float]) -> BuildResult:
    """Turn the per-pose progress into the raw-record format, then into a Scene (and frames)."""
    poses = {(i, k): prog.load(i, k) for i in range(len(grid_xz)) for k in range(N_HEADINGS)}
    missing = [ik for ik, p in poses.items() if p is None]
    if missing:
        raise RuntimeError(f"{len(missing)} poses missing in {prog.dir}, e.g. {missing[0]}")
    failed = sorted({i for (i, _), p in poses.items() if not p["ok"]})
    known = set(OBJECT_TYPES)
    nodes: dict[str, dict] = {}  # first-seen order, as in the recordings
    dropped: set[str] = set()
    frame_list, viewpoints = [], {}
    for (i, k), pose in poses.items():
        if i in failed:
            continue
        x, z = grid_xz[i]
        seen = []
        for obj in pose["objects"]:
            oid = obj["objectId"].replace(",", ".")
            if obj["objectType"] not in known:
                dropped.add(obj["objectType"])
                continue
            v = soft_visibility(obj["distance"], s_max_of(obj), **vis)
            if v <= 0.0:  # underflow far away: the Scene format needs v in (0, 1]
                continue
            if oid not in nodes:
                p = obj["position"]
                nodes[oid] = {"object_id": oid, "name": obj["objectType"],
                              "position": [p["x"], p["y"], p["z"]], "visibility": 1,
                              "properties": obj}
            seen.append({oid: v})
        viewpoints[f"{ {'x': x, 'z': z}!r}_{90 * k}"] = seen  # the recordings' key format
        frame_list.append((x, z, 90 * k, i, k))
    frame_objects = ([o for o in pose["objects"] if o["objectType"] in known]
                     for (i, _), pose in poses.items() if i not in failed)
    edges = [{"source": s, "target": t, "relation": r}
             for s, t, r in union_relations(frame_objects)
             if all(e in nodes or e == "Wall" for e in (s, t))]
    record = {"nodes": list(nodes.values()), "edges": edges, "viewpoint_to_objects": viewpoints}
    built = scene_from_record(scene, record, where=f"{scene} (built from AI2-THOR)")

    frames_path = None
    if frames:
        order = sorted(frame_list, key=lambda f: built.pose_index(f[0], f[1], f[2]))
        blobs = [prog.path(i, k, f".{frame_format}").read_bytes() for *_, i, k in order]
        frames_path = out_dir / f"{scene}.frames.npz"
        atomic_savez(frames_path, {  # PNG/JPEG bytes are compressed already
            "scene": np.array(scene), "format": np.array(frame_format),
            "pose_index": np.array([built.pose_index(*f[:3]) for f in order], np.int32),
            "offsets": np.cumsum([0] + [len(b) for b in blobs], dtype=np.int64),
            "data": np.frombuffer(b"".join(blobs), dtype=np.uint8)}, compressed=False)
    scene_path = save_scene(built, out_dir / f"{scene}.scene.npz")
    shutil.rmtree(prog.dir)
    return BuildResult(built, scene_path, frames_path,
                       tuple(tuple(grid_xz[i]) for i in failed), tuple(sorted(dropped)))


class Frames:
    """The RGB frames written by ``--frames``: ``Frames(path)[pose_index]`` → (H, W, 3) uint8."""

    def __init__(self, path: str | Path) -> None:
        with np.load(path, allow_pickle=False) as npz:
            self.scene = str(npz["scene"])
            self.format = str(npz["format"])
            self.pose_index = npz["pose_index"]
            self._offsets = npz["offsets"]
            self._data = npz["data"]
        self._row = {int(p): r for r, p in enumerate(self.pose_index)}

    def __len__(self) -> int:
        return len(self._row)

    def __getitem__(self, pose_index: int) -> np.ndarray:
        r = self._row[int(pose_index)]
        buf = self._data[self._offsets[r]:self._offsets[r + 1]]
        bgr = cv2.imdecode(buf, cv2.IMREAD_COLOR)
        return np.ascontiguousarray(bgr[..., ::-1])


def main(argv: list[str] | None = None,
         controller_factory: Callable[..., Any] = make_controller) -> BuildResult:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scene", required=True, help="iTHOR scene, e.g. FloorPlan20")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--grid", type=float, default=GRID_SIZE, help="grid size (m)")
    parser.add_argument("--frames", action="store_true", help="also save every pose's RGB frame")
    parser.add_argument("--frame-format", choices=("png", "jpg"), default="png")
    parser.add_argument("--resume", action="store_true", help="continue an interrupted run")
    parser.add_argument("--sigma", type=float, default=THESIS_VISIBILITY["sigma"],
                        help="eq. 13 steepness (1/m); FloorPlan1-12 were recorded with 1.5")
    parser.add_argument("--c-base", type=float, default=THESIS_VISIBILITY["c_base"],
                        help="eq. 14 base centre (m); FloorPlan1-12 were recorded with 2.9")
    parser.add_argument("--width", type=int, default=300)
    parser.add_argument("--height", type=int, default=300)
    parser.add_argument("--fov", type=float, default=90.0, help="field of view (degrees)")
    parser.add_argument("--visibility-distance", type=float, default=50.0, help="metres")
    parser.add_argument("--cloud-rendering", action="store_true",
                        help="headless rendering on a Vulkan GPU (ai2thor CloudRendering)")
    args = parser.parse_args(argv)
    try:
        controller = controller_factory(
            scene=args.scene, grid=args.grid, width=args.width, height=args.height,
            field_of_view=args.fov, visibility_distance=args.visibility_distance,
            cloud_rendering=args.cloud_rendering)
    except ThorUnavailableError as exc:
        parser.exit(2, f"error: {exc}\n")
    try:
        result = build_scene(controller, args.scene, args.out, grid=args.grid, frames=args.frames,
                             resume=args.resume, frame_format=args.frame_format,
                             vis_params={"sigma": args.sigma, "c_base": args.c_base})
    finally:
        controller.stop()
    s = result.scene
    print(f"wrote {result.scene_path}: {s.n_objects} objects, {s.n_edges} relations "
          f"(+{s.n_dropped_wall_edges} to Wall), {s.n_positions} positions")
    if result.frames_path:
        print(f"wrote {result.frames_path}")
    if result.failed_positions:
        print(f"dropped {len(result.failed_positions)} positions where Teleport failed")
    if result.dropped_types:
        print(f"object types outside OBJECT_TYPES, not nodes: {', '.join(result.dropped_types)}")
    return result


if __name__ == "__main__":
    run_command(main)
