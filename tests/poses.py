"""Poses with a known motion outcome, found with a scene's hidden data (the wrappers under test
see only that a move failed)."""

from __future__ import annotations

from sb3_essgg.envs.motion import AHEAD
from sb3_essgg.scenes.scene import Scene


def blocked_ahead(scene: Scene) -> tuple[float, float, int, tuple[int, int]]:
    """(x, z, heading index, cell) of the first grid pose whose cell ahead is not reachable."""
    for x, z in scene.grid_xz:
        c = scene.cell(x, z)
        for k in range(4):
            if scene.position_index_of_cell((c[0] + AHEAD[k][0], c[1] + AHEAD[k][1])) < 0:
                return float(x), float(z), k, c
    raise ValueError(f"scene {scene.name!r}: no pose faces an unreachable cell")
