"""A stand-in for ``ai2thor.controller.Controller`` that answers from a recorded raw scene.

Used to test :mod:`sb3_essgg.scenes.pipeline.build_thor` without Unity (a test double). It
implements the few actions the builder needs — ``GetReachablePositions``, ``Teleport`` and
``Pass`` — and returns events with
``metadata`` (``objects``, ``actionReturn``, ``lastActionSuccess``, ``errorMessage``, ``agent``)
and an RGB ``frame``, like AI2-THOR 5.0:

* reachable positions are the recorded grid, in recording order, at the agent's centre height;
* ``metadata["objects"]`` lists every recorded object in one fixed order (a total order consistent
  with every pose's recorded order, as AI2-THOR's is), with the raw recorded metadata and
  ``visible`` set for the objects recorded visible from the current pose;
* ``distance`` of a visible object inverts eq. 13–14 with the recording's parameters, so that the
  builder recovers the recorded v exactly; for an invisible one it is the straight distance from
  the agent's position to the object's position (what AI2-THOR's ``distance`` measures);
* ``frame`` is a small deterministic synthetic image of the pose (not a rendering).
"""

from __future__ import annotations

import heapq
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from sb3_essgg.scenes.pipeline.convert import parse_viewpoint_key
from sb3_essgg.scenes.pipeline.relations import (
    load_record,
    node_metadata,
    recorded_visibility_params,
    s_max_of,
    soft_visibility_distance,
)

#: Height (m) of the standing iTHOR agent's position (capsule centre) above a floor at y = 0.
AGENT_Y = 0.9009992


class StandinInterrupt(RuntimeError):
    """Raised by the stand-in after ``fail_after_passes`` ``Pass`` actions (to test resuming)."""


def _global_order(record: dict) -> list[str]:
    """Object ids in one order that agrees with every pose's recorded order (Kahn, stable)."""
    ids = [n["object_id"] for n in record["nodes"]]
    rank = {oid: i for i, oid in enumerate(ids)}
    after: dict[str, set[str]] = {oid: set() for oid in ids}
    n_before = dict.fromkeys(ids, 0)
    for entries in record["viewpoint_to_objects"].values():
        seq = [next(iter(e)) for e in entries]
        for a, b in zip(seq, seq[1:], strict=False):
            if b not in after[a]:
                after[a].add(b)
                n_before[b] += 1
    heap = [(rank[o], o) for o in ids if n_before[o] == 0]
    heapq.heapify(heap)
    order = []
    while heap:
        _, o = heapq.heappop(heap)
        order.append(o)
        for b in after[o]:
            n_before[b] -= 1
            if n_before[b] == 0:
                heapq.heappush(heap, (rank[b], b))
    if len(order) != len(ids):
        raise ValueError("the recorded per-pose object orders are inconsistent")
    return order


class RecordedController:
    """Controller-like object over one raw ``FloorPlanN.json.gz`` recording.

    Args:
        source: path of the raw recording, or the decoded record.
        scene: scene name (default: from the file name); selects the eq. 13–14 parameters.
        vis_params: ``{"sigma", "c_base"}`` to invert v with (default: the recording's).
        frame_shape: (height, width) of the synthetic RGB frames, pixels.
        fail_after_passes: raise :class:`StandinInterrupt` on that many-plus-one-th ``Pass``.
    """

    def __init__(self, source: str | Path | dict, scene: str | None = None,
                 vis_params: dict[str, float] | None = None,
                 frame_shape: tuple[int, int] = (32, 32),
                 fail_after_passes: int | None = None) -> None:
        if isinstance(source, dict):
            record, name = source, scene
        else:
            record, name = load_record(source), scene or Path(source).name.split(".")[0]
        if name is None:
            raise ValueError("scene name required when passing a decoded record")
        self.scene = name
        self.vis_params = vis_params or recorded_visibility_params(name)
        self.frame_shape = frame_shape
        self.fail_after_passes = fail_after_passes
        self.n_passes = 0
        self.stopped = False
        self._meta = {n["object_id"]: node_metadata(n) for n in record["nodes"]}
        self._order = _global_order(record)
        self._poses: dict[tuple[float, float, int], dict[str, float]] = {}
        grid: dict[tuple[float, float], None] = {}  # ordered set: recording order
        for key, entries in record["viewpoint_to_objects"].items():
            x, z, h = parse_viewpoint_key(key)
            self._poses[(x, z, h)] = {oid: float(v) for e in entries for oid, v in e.items()}
            grid[(x, z)] = None
        self._grid = list(grid)
        self._pose: tuple[float, float, int] | None = None

    # -- the Controller API the builder uses -----------------------------------------------------
    def step(self, action: str | dict | None = None, **kwargs: Any) -> SimpleNamespace:
        """Run one action (``step("Pass")``, ``step(action="Teleport", …)`` or a dict)."""
        if isinstance(action, dict):
            kwargs = {**action, **kwargs}
            action = kwargs.pop("action")
        if action == "GetReachablePositions":
            positions = [{"x": x, "y": AGENT_Y, "z": z} for x, z in self._grid]
            return self._event(action_return=positions)
        if action == "Teleport":
            return self._teleport(**kwargs)
        if action == "Pass":
            if self.fail_after_passes is not None and self.n_passes >= self.fail_after_passes:
                raise StandinInterrupt(f"stand-in interrupted after {self.n_passes} passes")
            self.n_passes += 1
            return self._event()
        return self._event(success=False, error=f"stand-in does not implement {action!r}")

    def stop(self) -> None:
        self.stopped = True

    # -- internals -------------------------------------------------------------------------------
    def _teleport(self, position: dict, rotation: dict | float | None = None, horizon: float = 0.0,
                  standing: bool = True, **_: Any) -> SimpleNamespace:
        yaw = rotation.get("y", 0.0) if isinstance(rotation, dict) else float(rotation or 0.0)
        key = (float(position["x"]), float(position["z"]), int(round(yaw)) % 360)
        if key not in self._poses or horizon != 0 or not standing:
            self._pose = None
            return self._event(success=False, error=f"no recorded pose {key} (horizon "
                               f"{horizon}, standing {standing})")
        self._pose = key
        return self._event()

    def _objects(self) -> list[dict]:
        visible = self._poses.get(self._pose, {}) if self._pose else {}
        ax, az = (self._pose[0], self._pose[1]) if self._pose else (0.0, 0.0)
        out = []
        for oid in self._order:
            obj = dict(self._meta[oid])  # shallow: nested dicts are shared and read-only
            obj["objectId"] = oid
            obj["visible"] = oid in visible
            if oid in visible:
                obj["distance"] = soft_visibility_distance(visible[oid], s_max_of(obj),
                                                           **self.vis_params)
            else:
                p = obj["position"]
                obj["distance"] = math.dist((ax, AGENT_Y, az), (p["x"], p["y"], p["z"]))
            out.append(obj)
        return out

    def _frame(self) -> np.ndarray:
        h, w = self.frame_shape
        if self._pose is None:
            return np.zeros((h, w, 3), dtype=np.uint8)
        x, z, yaw = self._pose
        seed = int(round(x * 4)) * 7919 + int(round(z * 4)) * 104729 + yaw
        rng = np.random.default_rng(abs(seed))
        base = rng.integers(0, 256, size=3, dtype=np.uint8)
        ramp = np.linspace(0, 63, w, dtype=np.uint8)[None, :, None]
        return (np.broadcast_to(base, (h, w, 3)) + ramp).astype(np.uint8)

    def _event(self, success: bool = True, error: str = "", action_return: Any = None
               ) -> SimpleNamespace:
        agent = None
        if self._pose is not None:
            x, z, yaw = self._pose
            agent = {"position": {"x": x, "y": AGENT_Y, "z": z},
                     "rotation": {"x": 0.0, "y": float(yaw), "z": 0.0}, "cameraHorizon": 0.0,
                     "isStanding": True}
        metadata = {"lastActionSuccess": success, "errorMessage": error,
                    "actionReturn": action_return, "agent": agent, "sceneName": self.scene,
                    "objects": self._objects()}
        return SimpleNamespace(metadata=metadata, frame=self._frame())
