"""Top-down (bird's-eye) image of an episode, drawn with OpenCV.

World x runs to the image's right and world z up the image (rows are flipped). Layers, bottom
to top: the agent's reachable grid as light cells, object footprints (x-z rectangles of their
AABBs; green when seen, grey otherwise, larger ones first so small objects stay visible), then
the trajectory as a polyline with a heading arrow per pose and start/end markers. Below the map
a panel holds the legend, a 1 m scale bar and, when given, the Node Recall after each step.

A footprint covering more than half of the image extent (e.g. the "Floor" object, which spans
most of the room) is drawn as an outline only, since filling it would hide everything below it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from sb3_essgg.io import atomic_write_bytes

__all__ = ["top_down"]

GRID_SIZE = 0.25  # metres: AI2-THOR's reachable-position grid spacing
MARGIN = 0.5  # metres of padding around the drawn content
HUGE_FOOTPRINT = 0.5  # footprint area / extent area above which a box is only outlined
MAX_SIDE = 2048  # pixels; pixels_per_metre is reduced if the extent would exceed this

# RGB colours.
_BACKGROUND = (255, 255, 255)
_CELL = (222, 230, 240)
_SEEN_FILL, _SEEN_EDGE = (120, 200, 120), (40, 120, 40)
_UNSEEN_FILL, _UNSEEN_EDGE = (185, 185, 185), (100, 100, 100)
_HUGE_EDGE = (150, 150, 150)
_PATH = (40, 90, 220)
_START = (0, 160, 255)
_END = (220, 30, 30)
_TEXT = (20, 20, 20)


@dataclass(frozen=True)
class _MapFrame:
    """World x-z rectangle ``[lo_xz, hi_xz]`` (metres) drawn at ``ppm`` pixels per metre."""

    lo_xz: np.ndarray  # (2,) metres
    hi_xz: np.ndarray  # (2,) metres
    ppm: float

    @property
    def size_m(self) -> np.ndarray:
        """(2,) extent in metres (x, z)."""
        return self.hi_xz - self.lo_xz

    @property
    def shape_px(self) -> tuple[int, int]:
        """``(width, height)`` of the map in pixels."""
        width, height = (np.ceil(self.size_m * self.ppm).astype(int) + 1).tolist()
        return width, height

    def to_px(self, xz: np.ndarray) -> np.ndarray:
        """(…,2) world x-z metres -> (…,2) int32 pixel (col, row); +z points up the image."""
        xz = np.asarray(xz, dtype=np.float64)
        col = (xz[..., 0] - self.lo_xz[0]) * self.ppm
        row = (self.hi_xz[1] - xz[..., 1]) * self.ppm
        return np.round(np.stack([col, row], axis=-1)).astype(np.int32)


def _map_frame(cells: np.ndarray, bmin: np.ndarray, bmax: np.ndarray, poses: np.ndarray,
               pixels_per_metre: int) -> _MapFrame:
    """Union of grid cells (P,2), footprints (N,3 AABBs) and poses (T,3), plus ``MARGIN``;
    around (0, 0) if all are empty. The scale is capped so no side exceeds ``MAX_SIDE``."""
    half = GRID_SIZE / 2.0
    lows = [cells - half, bmin[:, [0, 2]], poses[:, :2]]
    highs = [cells + half, bmax[:, [0, 2]], poses[:, :2]]
    lo_all, hi_all = np.concatenate(lows), np.concatenate(highs)
    if len(lo_all) == 0:
        lo_xz, hi_xz = np.zeros(2), np.zeros(2)
    else:
        lo_xz, hi_xz = lo_all.min(axis=0), hi_all.max(axis=0)
    lo_xz, hi_xz = lo_xz - MARGIN, hi_xz + MARGIN
    ppm = float(min(pixels_per_metre, MAX_SIDE / float((hi_xz - lo_xz).max())))
    return _MapFrame(lo_xz, hi_xz, ppm)


def _draw_cells(img: np.ndarray, frame: _MapFrame, cells: np.ndarray) -> None:
    """Reachable cells (P,2 centres), shrunk by one pixel per side so the grid stays readable."""
    half = GRID_SIZE / 2.0
    to_px = frame.to_px
    for (c0, r1), (c1, r0) in zip(to_px(cells - half), to_px(cells + half), strict=True):
        cv2.rectangle(img, (int(c0) + 1, int(r0) + 1), (int(c1) - 1, int(r1) - 1), _CELL, -1)


def _draw_footprints(img: np.ndarray, frame: _MapFrame, bmin: np.ndarray, bmax: np.ndarray,
                     seen: np.ndarray) -> None:
    """Footprints of (N,3) AABBs, largest first so that small objects on top of big ones stay
    visible; filled green where ``seen`` (N,) else grey; huge ones only outlined."""
    area = np.prod(bmax[:, [0, 2]] - bmin[:, [0, 2]], axis=1)
    huge = area > HUGE_FOOTPRINT * float(np.prod(frame.size_m))
    p_lo, p_hi = frame.to_px(bmin[:, [0, 2]]), frame.to_px(bmax[:, [0, 2]])
    for i in np.argsort(-area, kind="stable").tolist():
        top_left = (int(p_lo[i, 0]), int(p_hi[i, 1]))
        bottom_right = (int(p_hi[i, 0]), int(p_lo[i, 1]))
        if huge[i]:
            cv2.rectangle(img, top_left, bottom_right, _HUGE_EDGE, 1)
            continue
        fill, edge = (_SEEN_FILL, _SEEN_EDGE) if seen[i] else (_UNSEEN_FILL, _UNSEEN_EDGE)
        cv2.rectangle(img, top_left, bottom_right, fill, -1)
        cv2.rectangle(img, top_left, bottom_right, edge, 1)


def _draw_trajectory(img: np.ndarray, frame: _MapFrame, poses: np.ndarray) -> None:
    """Poses (T,3) ``(x, z, heading_deg)``: polyline, a short heading arrow per pose, then the
    start (circle) and end (square) markers on top. Nothing for T = 0."""
    if not len(poses):
        return
    pts = frame.to_px(poses[:, :2])
    if len(pts) > 1:
        cv2.polylines(img, [pts.reshape(-1, 1, 2)], False, _PATH, 2, cv2.LINE_AA)
    rad = np.radians(poses[:, 2])
    tips = frame.to_px(poses[:, :2] + 0.18 * np.stack([np.sin(rad), np.cos(rad)], axis=1))
    for p, q in zip(pts.tolist(), tips.tolist(), strict=True):
        cv2.arrowedLine(img, tuple(p), tuple(q), _PATH, 1, cv2.LINE_AA, 0, 0.4)
    marker = max(4, int(round(0.08 * frame.ppm)))
    cv2.circle(img, tuple(pts[0].tolist()), marker, _START, -1, cv2.LINE_AA)
    end = pts[-1].tolist()
    cv2.rectangle(
        img, (end[0] - marker, end[1] - marker), (end[0] + marker, end[1] + marker), _END, -1
    )


def _with_banner(img: np.ndarray, title: str) -> np.ndarray:
    """``img`` (H,W,3) with a 28-pixel title banner stacked above it."""
    banner = np.full((28, img.shape[1], 3), _BACKGROUND, dtype=np.uint8)
    cv2.putText(banner, title, (6, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, _TEXT, 1, cv2.LINE_AA)
    return np.concatenate([banner, img], axis=0)


def _legend_panel(width: int, frame: _MapFrame, recalls: Sequence[float] | None
                  ) -> np.ndarray:
    """(H, width, 3) panel under the map: the symbols, a 1 m scale bar and, with ``recalls``
    (Node Recall after 0 … T steps), a small plot of recall per step."""
    font, small = cv2.FONT_HERSHEY_SIMPLEX, 0.42
    panel = np.full((58 if recalls is None else 118, width, 3), _BACKGROUND, dtype=np.uint8)
    x = 8
    items = [("start", _START, "circle"), ("end", _END, "square"), ("path", _PATH, "line"),
             ("seen", _SEEN_FILL, "box"), ("not seen", _UNSEEN_FILL, "box"),
             ("reachable", _CELL, "box")]
    for text, colour, kind in items:
        if kind == "circle":
            cv2.circle(panel, (x + 6, 14), 5, colour, -1, cv2.LINE_AA)
        elif kind == "square":
            cv2.rectangle(panel, (x + 1, 9), (x + 11, 19), colour, -1)
        elif kind == "line":
            cv2.line(panel, (x, 14), (x + 12, 14), colour, 2, cv2.LINE_AA)
        else:
            cv2.rectangle(panel, (x, 8), (x + 12, 20), colour, -1)
        cv2.putText(panel, text, (x + 16, 19), font, small, _TEXT, 1, cv2.LINE_AA)
        x += 24 + cv2.getTextSize(text, font, small, 1)[0][0]
    metre = int(round(frame.ppm))  # scale bar: 1 m
    cv2.line(panel, (8, 40), (8 + metre, 40), _TEXT, 2)
    for end in (8, 8 + metre):
        cv2.line(panel, (end, 35), (end, 45), _TEXT, 1)
    cv2.putText(panel, "1 m", (14 + metre, 45), font, small, _TEXT, 1, cv2.LINE_AA)
    if recalls is not None and len(recalls):
        r = np.clip(np.asarray(recalls, dtype=np.float64), 0.0, 1.0)
        x0, x1, y0, y1 = 40, width - 12, 110, 62  # plot box: bottom y0, top y1
        cv2.rectangle(panel, (x0, y1), (x1, y0), (200, 200, 200), 1)
        xs = x0 + np.arange(len(r)) * (x1 - x0) / max(1, len(r) - 1)
        pts = np.stack([xs, y0 - r * (y0 - y1)], axis=1).round().astype(np.int32)
        cv2.polylines(panel, [pts.reshape(-1, 1, 2)], False, _SEEN_EDGE, 2, cv2.LINE_AA)
        cv2.putText(panel, "recall", (2, 80), font, 0.36, _TEXT, 1, cv2.LINE_AA)
        cv2.putText(panel, f"1.0 / step {len(r) - 1}", (x0 + 4, y1 + 12), font, 0.36, _TEXT,
                    1, cv2.LINE_AA)
    return panel


def top_down(
    box_min: np.ndarray,
    box_max: np.ndarray,
    type_ids: np.ndarray,
    reachable_xz: np.ndarray,
    trajectory: Sequence[tuple[float, float, float]],
    seen: np.ndarray | None = None,
    path: str | os.PathLike | None = None,
    title: str | None = None,
    pixels_per_metre: int = 80,
    recalls: Sequence[float] | None = None,
    legend: bool = True,
) -> np.ndarray:
    """Draw an episode from above.

    Args:
        box_min, box_max: (N,3) float world AABB corners (x, y, z metres); only x and z are used.
        type_ids: (N,) int object types (only checked for length; colour encodes ``seen``).
        reachable_xz: (P,2) metres, the agent's reachable grid (0.25 m spacing), drawn as cells.
        trajectory: the agent's poses ``(x, z, heading_deg)``, AI2-THOR yaw (0 -> +z, 90 -> +x).
        seen: (N,) bool, footprints filled green where True; None means all unseen.
        path: when given, the image is also written there as a PNG, atomically (temporary file
            in the same directory, then ``os.replace``); parent directories are created.
        title: optional text drawn in a banner above the map.
        pixels_per_metre: map scale; lowered automatically so no side exceeds ``MAX_SIDE``.
        recalls: optional Node Recall after 0 … T steps, plotted under the map.
        legend: draw the panel under the map (False: the map alone).

    Returns:
        (H,W,3) uint8 RGB image: the title banner (if any), the map, and a panel with the
        legend, a 1 m scale bar and (with ``recalls``) the recall per step.
    """
    bmin = np.asarray(box_min, dtype=np.float64).reshape(-1, 3)
    bmax = np.asarray(box_max, dtype=np.float64).reshape(-1, 3)
    n = len(bmin)
    if len(bmax) != n or len(np.asarray(type_ids).reshape(-1)) != n:
        raise ValueError("box_min, box_max and type_ids must have the same length")
    seen_arr = np.zeros(n, dtype=bool) if seen is None else np.asarray(seen, dtype=bool)
    if seen_arr.shape != (n,):
        raise ValueError(f"seen must have shape ({n},), got {seen_arr.shape}")
    cells = np.asarray(reachable_xz, dtype=np.float64).reshape(-1, 2)
    poses = np.asarray(trajectory, dtype=np.float64).reshape(-1, 3)

    frame = _map_frame(cells, bmin, bmax, poses, pixels_per_metre)
    width, height = frame.shape_px
    img = np.full((height, width, 3), _BACKGROUND, dtype=np.uint8)
    _draw_cells(img, frame, cells)
    _draw_footprints(img, frame, bmin, bmax, seen_arr)
    _draw_trajectory(img, frame, poses)
    if legend:
        img = np.concatenate([img, _legend_panel(width, frame, recalls)], axis=0)
    if title:
        img = _with_banner(img, title)
    if path is not None:
        _write_png_atomic(img, path)
    return img


def _write_png_atomic(img_rgb: np.ndarray, path: str | os.PathLike) -> None:
    """Encode ``img_rgb`` (H, W, 3) RGB as PNG and write it atomically."""
    ok, buf = cv2.imencode(".png", cv2.cvtColor(img_rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError(f"PNG encoding failed for {os.fspath(path)}")
    atomic_write_bytes(path, buf.tobytes())
