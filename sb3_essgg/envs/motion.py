"""The agent's motion rule on a scene's reachable grid, shared by the env and the expert, the
flat encoding of the (move, rotate) actions, and the check of poses given by a user.

Cells are integer grid coordinates ``(round(x / 0.25), round(z / 0.25))``; headings are indices
``k`` (``90·k`` degrees, AI2-THOR yaw: 0 looks along +z, 90 along +x).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np

from sb3_essgg.scenes.scene import N_HEADINGS, Scene

MOVES = ("Pass", "MoveAhead", "MoveBack", "MoveLeft", "MoveRight")
ROTATIONS = ("Pass", "RotateLeft", "RotateRight")
# Grid step (dx, dz) of "ahead" per heading index: 0° → +z, 90° → +x, 180° → −z, 270° → −x.
AHEAD = ((0, 1), (1, 0), (0, -1), (-1, 0))
# Heading-index offset whose "ahead" is the move's direction (Ahead, Back, Left, Right).
MOVE_OFFSET = {1: 0, 2: 2, 3: 3, 4: 1}
ROTATE_DELTA = (0, -1, 1)
#: Flat actions ``move * 3 + rotate`` (0 = Stop), as in the ``last_action`` observation.
N_ACTIONS = len(MOVES) * len(ROTATIONS)
#: ``last_action`` value before the first step of an episode.
START_ACTION = N_ACTIONS


def encode_action(move: int, rotate: int) -> int:
    """Flat index ``move * 3 + rotate`` of a (move, rotate) pair (Stop = 0)."""
    return int(move) * len(ROTATIONS) + int(rotate)


def decode_action(flat: int) -> tuple[int, int]:
    """(move, rotate) of a flat index ``move * 3 + rotate`` in [0, 15)."""
    if not 0 <= int(flat) < N_ACTIONS:
        raise ValueError(f"flat action {flat!r}: expected an integer in [0, {N_ACTIONS})")
    return divmod(int(flat), len(ROTATIONS))


def heading_of(sin: float, cos: float) -> int:
    """Heading index 0–3 of an observed pose's sin and cos (0 looks along +z, 1 along +x)."""
    return int(round(math.degrees(math.atan2(float(sin), float(cos))) / 90.0)) % N_HEADINGS


def move_target(cell: tuple[int, int], heading: int, move: int) -> tuple[int, int]:
    """The cell ``move`` (1 MoveAhead … 4 MoveRight) tries to enter from ``cell`` facing
    ``heading``, reached or not (the move is applied before the rotation of its action)."""
    dx, dz = AHEAD[(heading + MOVE_OFFSET[move]) % N_HEADINGS]
    return cell[0] + dx, cell[1] + dz


def next_pose(scene: Scene, cell: tuple[int, int], heading: int, move: int, rotate: int
              ) -> tuple[tuple[int, int], int, bool]:
    """Apply ``move`` (0 Pass … 4 MoveRight, 0.25 m relative to the heading; left/right strafe),
    then ``rotate`` (0 Pass, 1 RotateLeft, 2 RotateRight, ±90°). A move onto a cell that is not
    reachable keeps the cell; rotations always succeed.

    Returns ``(cell, heading, moved_ok)``; ``moved_ok`` is True when no move was asked.
    """
    ok = True
    if move:
        target = move_target(cell, heading, move)
        ok = scene.position_index_of_cell(target) >= 0
        if ok:
            cell = target
    return cell, (heading + ROTATE_DELTA[rotate]) % N_HEADINGS, ok


def checked_pose_index(scene: Scene, pose: Any) -> int:
    """Pose index of a pose given by a user (e.g. ``reset(options={"pose": …})``) =
    (x, z, heading_deg): finite numbers, x and z on the scene's grid (not snapped to it), a
    reachable position, a multiple of 90°; else a ValueError saying which part is wrong and
    what was expected."""
    expected = "expected (x, z, heading_deg) as three finite numbers"
    if isinstance(pose, (str, bytes)) or not isinstance(pose, Sequence | np.ndarray):
        raise ValueError(f"reset pose {pose!r}: {expected}")
    values = list(pose)
    if len(values) != 3:
        raise ValueError(f"reset pose {pose!r} has {len(values)} entries: {expected}")
    for name, v in zip(("x", "z", "heading_deg"), values, strict=True):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
            raise ValueError(f"reset pose {pose!r}: {name}={v!r}: {expected}")
    x, z, heading = (float(v) for v in values)
    g = scene.grid_size
    for name, v in (("x", x), ("z", z)):
        cells = v / g
        if abs(cells - round(cells)) > 1e-4:  # 1e-4 of a cell: 0.025 mm on a 0.25 m grid
            raise ValueError(f"reset pose {pose!r}: {name}={v} is not on the {g} m grid of "
                             f"scene {scene.name!r} (expected a multiple of {g}, e.g. "
                             f"{round(cells) * g})")
    return scene.pose_index(x, z, heading)  # ValueError if unreachable or not a multiple of 90°
