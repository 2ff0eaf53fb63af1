"""An independent, deliberately plain re-implementation of the ESSGG rules for the tests.

It shares no code with ``sb3_essgg.envs``: poses are moved with trigonometry on metres, views are
read as Python dicts, and eq. 15 / eq. 17–19 are written out literally.
"""

from __future__ import annotations

import math

from sb3_essgg.scenes import Scene

ALPHA, THRESHOLD = 0.9, 0.8
L_NODE, L_P, L_D = 0.1, 0.5, 0.001


def view(scene: Scene, x: float, z: float, heading: int) -> dict[int, float]:
    """{node index: v} recorded for a pose."""
    objs, vals = scene.visible(scene.pose_index(x, z, heading))
    return {int(o): float(v) for o, v in zip(objs, vals, strict=True)}


def reachable(scene: Scene, x: float, z: float) -> bool:
    return any(abs(px - x) < 1e-6 and abs(pz - z) < 1e-6 for px, pz in scene.grid_xz.tolist())


def move(x: float, z: float, heading: int, m: int) -> tuple[float, float]:
    """Target of move m (1 ahead, 2 back, 3 left, 4 right) in metres; 0° looks along +z."""
    if m == 0:
        return x, z
    angle = {1: 0, 2: 180, 3: -90, 4: 90}[m]
    rad = math.radians(heading + angle)
    return round(x + 0.25 * math.sin(rad), 6), round(z + 0.25 * math.cos(rad), 6)


class Reference:
    def __init__(self, scene: Scene, x: float, z: float, heading: int, rho: float,
                 mode: str = "every_step") -> None:
        self.scene, self.rho, self.mode = scene, rho, mode
        self.x, self.z, self.h = x, z, heading
        self.V: dict[int, float] = {}
        self.edges: set[tuple[int, int, int]] = set()
        self.pairs: set[tuple[int, float, float, int]] = set()
        self.poses: set[tuple[float, float, int]] = set()
        self.credited: set[tuple[float, float, int]] = set()
        self.t = 0
        self.observe()

    def observe(self) -> None:
        seen = view(self.scene, self.x, self.z, self.h)
        pose = (self.x, self.z, self.h)
        first = pose not in self.poses
        self.poses.add(pose)
        for o, v in seen.items():
            self.pairs.add((o, self.x, self.z, self.h))
            if o not in self.V:
                self.V[o] = v
            elif (self.mode == "every_step" or (self.mode == "once_per_pose" and first)
                  or (self.mode == "once_per_position"
                      and (o, self.x, self.z) not in self.credited)):
                self.V[o] = 1 - (1 - self.V[o]) * (1 - ALPHA * v)
            self.credited.add((o, self.x, self.z))
        for (s, t), r in zip(self.scene.edges.tolist(), self.scene.edge_types.tolist(),
                             strict=True):
            if s in seen and t in seen:
                self.edges.add((s, t, r))

    def step(self, m: int, r: int) -> bool:
        nx, nz = move(self.x, self.z, self.h, m)
        ok = reachable(self.scene, nx, nz)
        if ok:
            self.x, self.z = nx, nz
        self.h = (self.h + {0: 0, 1: -90, 2: 90}[r]) % 360
        self.t += 1
        self.observe()
        return ok

    @property
    def recall(self) -> float:
        return sum(v >= THRESHOLD for v in self.V.values()) / self.scene.n_objects

    def score(self) -> float:
        p_node = sum(self.V.values()) / len(self.V) if self.V else 0.0
        r_edge = len(self.edges) / self.scene.n_edges
        return (L_NODE * (self.recall + L_P * p_node) + r_edge + L_P * 1.0
                + L_D * len(self.pairs) - self.rho * self.t)
