"""Schematic egocentric RGB-D rendering of axis-aligned boxes with NumPy (z-buffered).

There are no recorded camera frames, so the environment draws each object's world-space
axis-aligned bounding box (AABB) as six flat-shaded faces seen through a pinhole camera at
AI2-THOR's standing eye height with horizon 0 (optical axis horizontal).

Conventions (AI2-THOR / Unity, left-handed, y up):

* heading (yaw, degrees): 0 looks along +z, 90 along +x, 180 along -z, 270 along -x;
* image right is the agent's right (at heading 0, +x is to the image's right); image up is +y;
* depth is metres along the optical axis (camera-space z), ``max_depth`` where nothing is hit.

Occlusion uses a per-pixel z-buffer. Each front-facing face (back faces are culled; an AABB
shows at most three) is clipped against the near plane (Sutherland-Hodgman), projected,
rasterised inside its bounding ROI by an exact pixel-centre test and given per-pixel depth by
an analytic ray-plane intersection. All of this is vectorised over faces; the only per-face
Python work is slicing the ROI and the z-test.

The pixel-centre test (per-row spans from the polygon's edge equations) replaces
``cv2.fillConvexPoly``, which also fills every pixel an edge touches: with a z-buffer those
extra pixels make a face that meets another at an angle bleed over it as dotted lines along
the crease. Because every face is axis-aligned and the camera only yaws, the intersection depth
of a vertical face depends only on the pixel column and that of a horizontal face only on the
pixel row, so per-face depth is a 1-D array broadcast over the ROI.

A box that contains the camera is skipped: all its faces are back faces from inside, and drawing
them would wall off every other object (such boxes are over-approximating AABBs of cabinets,
shelves and the like, which the agent cannot really be inside).
"""

from __future__ import annotations

import colorsys
import functools
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["FACE_SHADE", "CameraConfig", "render_view", "type_colour"]


@dataclass(frozen=True)
class CameraConfig:
    """Pinhole camera looking horizontally from standing eye height.

    ``fov_deg`` is the horizontal field of view; pixels are square, so for a square image it is
    also the vertical one.
    """

    width: int = 224  # pixels
    height: int = 224  # pixels
    fov_deg: float = 90.0  # horizontal field of view, degrees
    camera_height: float = 1.5  # metres above the floor (world y)
    near: float = 0.05  # metres, near clipping plane
    max_depth: float = 20.0  # metres; background depth and far limit

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"image size must be positive, got {self.width}x{self.height}")
        if not 0.0 < self.fov_deg < 180.0:
            raise ValueError(f"fov_deg must be in (0, 180), got {self.fov_deg}")
        if not 0.0 < self.near < self.max_depth:
            raise ValueError(f"need 0 < near < max_depth, got {self.near}, {self.max_depth}")

    @property
    def focal(self) -> float:
        """Focal length in pixels (same for both axes: square pixels)."""
        return 0.5 * self.width / math.tan(math.radians(self.fov_deg) / 2.0)


# Faces in the order +x, -x, +y, -y, +z, -z. Corner c of a box has bit 0 / 1 / 2 set when its
# x / y / z coordinate is the box maximum; each row lists a face's corners in cyclic order.
_FACE_CORNERS = np.array(
    [[1, 3, 7, 5], [0, 2, 6, 4], [2, 3, 7, 6], [0, 1, 5, 4], [4, 5, 7, 6], [0, 1, 3, 2]]
)
_FACE_AXIS = (0, 0, 1, 1, 2, 2)
_FACE_SIGN = (1.0, -1.0, 1.0, -1.0, 1.0, -1.0)
_CORNER_BITS = np.array([[(c >> a) & 1 for a in range(3)] for c in range(8)], dtype=bool)
#: Brightness factor per face (+x, -x, +y, -y, +z, -z): fixed, so images are deterministic.
FACE_SHADE = np.array([0.8, 0.7, 1.0, 0.45, 0.62, 0.55])
FACE_SHADE.setflags(write=False)

_GOLDEN = 0.6180339887498949  # golden-ratio conjugate: successive hues land far apart


@functools.lru_cache(maxsize=1024)
def type_colour(type_index: int) -> tuple[int, int, int]:
    """Fixed RGB colour (0..255 each) for an object-type index (0..63 intended, any int >= 0).

    Hues step by the golden ratio; saturation and value alternate with the index's two lowest
    bits so that the few pairs whose hues come close still differ. Pure-Python float
    arithmetic, so the result is identical across runs and processes.
    """
    i = int(type_index)
    if i < 0:
        raise ValueError(f"type_index must be >= 0, got {type_index}")
    hue = (i * _GOLDEN) % 1.0
    sat = (0.85, 0.55)[i % 2]
    val = (0.95, 0.72)[(i // 2) % 2]
    r, g, b = colorsys.hsv_to_rgb(hue, sat, val)
    return (round(r * 255), round(g * 255), round(b * 255))


@functools.lru_cache(maxsize=16)
def _background(camera: CameraConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Read-only background RGB (H,W,3) uint8 and depth (H,W) float32 plus ray slopes.

    The slopes are the camera-space ray direction per column, ``(u - cx) / f`` (W,), and per
    row, ``-(v - cy) / f`` (H,), at pixel centres; a ray is ``(rx[col], ry[row], 1)``.
    """
    w, h, f = camera.width, camera.height, camera.focal
    rx = (np.arange(w) + 0.5 - 0.5 * w) / f
    ry = -(np.arange(h) + 0.5 - 0.5 * h) / f
    # Light "wall" fading towards the horizon above it, darker "floor" below, so that an empty
    # view is not pure black and the horizon stays visible.
    a = np.clip(ry / max(abs(ry[0]), 1e-9), -1.0, 1.0)[:, None]
    top, horizon_hi = np.array([205.0, 210.0, 220.0]), np.array([165.0, 170.0, 180.0])
    horizon_lo, bottom = np.array([105.0, 100.0, 95.0]), np.array([60.0, 57.0, 54.0])
    col = np.where(
        a >= 0.0, horizon_hi + a * (top - horizon_hi), horizon_lo - a * (bottom - horizon_lo)
    )
    rgb = np.ascontiguousarray(np.broadcast_to(np.round(col)[:, None, :], (h, w, 3)))
    rgb = rgb.astype(np.uint8)
    depth = np.full((h, w), camera.max_depth, dtype=np.float32)
    for arr in (rgb, depth, rx, ry):
        arr.setflags(write=False)
    return rgb, depth, rx, ry


def _clip(poly: list[tuple[float, ...]], axis: int, bound: float, keep_above: bool) -> list:
    """Sutherland-Hodgman clip of a convex polygon against one axis-aligned half-space.

    Keeps points with ``p[axis] >= bound`` (``keep_above``) or ``p[axis] <= bound``.
    """
    sign = 1.0 if keep_above else -1.0
    out: list[tuple[float, ...]] = []
    for i, p in enumerate(poly):
        q = poly[(i + 1) % len(poly)]
        dp, dq = sign * (p[axis] - bound), sign * (q[axis] - bound)
        if dp >= 0.0:
            out.append(p)
        if (dp >= 0.0) != (dq >= 0.0):
            t = dp / (dp - dq)
            out.append(tuple(a + t * (b - a) for a, b in zip(p, q, strict=True)))
    return out


@functools.lru_cache(maxsize=8)
def _pixel_centres(n: int) -> np.ndarray:
    """Read-only (n,) pixel-centre coordinates ``i + 0.5``."""
    arr = np.arange(n) + 0.5
    arr.setflags(write=False)
    return arr


def _row_spans(
    pu: np.ndarray, pv: np.ndarray, rows: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact per-row horizontal extent of convex polygons, sampled at pixel centres.

    ``pu, pv``: (F,M) polygon vertices in pixel units (either winding); ``rows``: (H,) row-centre
    coordinates. Each edge is a half-plane ``A u + B v + C >= 0`` (oriented inwards); on a row it
    bounds ``u`` from below (A > 0) or above (A < 0), or accepts/rejects the whole row (A == 0).
    A pixel centre ``(u, row)`` is inside iff ``lo[row] <= u <= hi[row]``.

    Returns lo, hi: (F,H) (lo = inf on rows the polygon misses) and twice the signed area (F,).
    """
    nu, nv = np.roll(pu, -1, axis=1), np.roll(pv, -1, axis=1)
    area2 = (pu * nv - nu * pv).sum(axis=1)
    orient = np.where(area2 >= 0.0, 1.0, -1.0)[:, None]
    a, b = -(nv - pv) * orient, (nu - pu) * orient
    c = -(a * pu + b * pv)
    val = -(b[..., None] * rows + c[..., None])  # (F,M,H): constraint A u >= val
    a = a[..., None]
    safe = np.where(a == 0.0, 1.0, a)
    lo = np.where(a > 0.0, val / safe, -np.inf).max(axis=1)
    hi = np.where(a < 0.0, val / safe, np.inf).min(axis=1)
    lo[np.any((a == 0.0) & (val > 0.0), axis=1)] = np.inf  # row outside a horizontal edge
    return lo, hi, area2


def _camera_space(
    bmin: np.ndarray, bmax: np.ndarray, cam: np.ndarray, s: float, c: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Camera-space coordinates (xc right, yc up, zc forward; metres) of every box corner.

    ``bmin, bmax``: (N,3) world AABBs; ``cam``: (3,) camera position; ``s, c``: sine and cosine
    of the heading. Returns three (N,8) arrays, corner order as in ``_CORNER_BITS``.
    """
    # Camera axes in world space: right = (c, 0, -s), up = +y, forward = (s, 0, c).
    rel = np.where(_CORNER_BITS, bmax[:, None, :], bmin[:, None, :]) - cam  # (N,8,3)
    xc = rel[..., 0] * c - rel[..., 2] * s
    yc = rel[..., 1]
    zc = rel[..., 0] * s + rel[..., 2] * c
    return xc, yc, zc


def _front_faces(
    bmin: np.ndarray, bmax: np.ndarray, cam: np.ndarray, xc: np.ndarray, yc: np.ndarray,
    zc: np.ndarray, camera: CameraConfig,
) -> tuple[np.ndarray, np.ndarray]:
    """The faces worth drawing, as ``(box_idx, face_idx)``, each (F,) int64.

    Box-level culling first: the camera inside the box (see module docstring), the box wholly
    behind the near plane, or wholly outside one side plane of the view frustum. Then back-face
    culling: a face is kept only when the camera is strictly on its outer side.
    """
    f, near = camera.focal, camera.near
    cx, cy = 0.5 * camera.width, 0.5 * camera.height
    inside = np.all((bmin < cam) & (cam < bmax), axis=1)
    keep = ~inside & (zc >= near).any(axis=1)
    keep &= ~(f * xc + cx * zc < 0.0).all(axis=1)
    keep &= ~(f * xc - cx * zc > 0.0).all(axis=1)
    keep &= ~(f * yc - cy * zc > 0.0).all(axis=1)
    keep &= ~(f * yc + cy * zc < 0.0).all(axis=1)
    front = np.empty((len(bmin), 6), dtype=bool)
    front[:, 0::2] = cam > bmax
    front[:, 1::2] = cam < bmin
    return np.nonzero(front & keep[:, None])


def _face_polygons(
    xc: np.ndarray, yc: np.ndarray, zc: np.ndarray, box_idx: np.ndarray, face_idx: np.ndarray,
    camera: CameraConfig,
) -> np.ndarray:
    """(F,5,3) face polygons in pixel space: ``(u, v, camera-space depth)`` per vertex.

    Padded to 5 vertices by repeating the last one (a repeated vertex adds a zero-length edge,
    which constrains nothing). Only faces that straddle the near plane need a Python-level clip;
    the rest are projected corners of the box. A face clipped away entirely is all ``inf``, so
    its ROI comes out empty.
    """
    f, near = camera.focal, camera.near
    cx, cy = 0.5 * camera.width, 0.5 * camera.height
    zs = np.maximum(zc, near)  # only used for corners in front of the near plane
    u, v = cx + f * xc / zs, cy - f * yc / zs
    fidx = _FACE_CORNERS[face_idx]  # (F,4)
    bidx = box_idx[:, None]
    fz = zc[bidx, fidx]
    polys = np.stack([u[bidx, fidx], v[bidx, fidx], fz], axis=-1)  # (F,4,3)
    polys = np.concatenate([polys, polys[:, 3:]], axis=1)  # (F,5,3)
    for i in np.nonzero(fz.min(axis=1) < near)[0].tolist():
        cam_pts = np.stack([xc, yc, zc], axis=-1)[box_idx[i], fidx[i]]
        poly = _clip([tuple(p) for p in cam_pts.tolist()], 2, near, True)  # 0, 3, 4 or 5 pts
        if len(poly) < 3:
            polys[i] = np.inf
            continue
        pa = np.array(poly + [poly[-1]] * (5 - len(poly)))
        polys[i] = np.stack(
            [cx + f * pa[:, 0] / pa[:, 2], cy - f * pa[:, 1] / pa[:, 2], pa[:, 2]], axis=-1
        )
    return polys


def _face_rois(
    pu: np.ndarray, pv: np.ndarray, width: int, height: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-face pixel ROI ``x0, x1, y0, y1`` (F,) each, float, half-open and clipped to the image.

    ``pu, pv``: (F,M) polygon vertices in pixels. The ROI holds the pixels whose centres
    ``i + 0.5`` lie in the polygon's bounding box.
    """
    with np.errstate(invalid="ignore"):  # inf polygons of fully clipped faces
        x0 = np.clip(np.ceil(pu.min(axis=1) - 0.5), 0, width)
        x1 = np.clip(np.floor(pu.max(axis=1) - 0.5) + 1, 0, width)
        y0 = np.clip(np.ceil(pv.min(axis=1) - 0.5), 0, height)
        y1 = np.clip(np.floor(pv.max(axis=1) - 0.5) + 1, 0, height)
    return x0, x1, y0, y1


def _face_depths(
    bmin: np.ndarray, bmax: np.ndarray, cam: np.ndarray, s: float, c: float,
    box_idx: np.ndarray, face_idx: np.ndarray, rx: np.ndarray, ry: np.ndarray,
    zmin: np.ndarray, zmax: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Depth of each face's plane along the pixel rays: ``t_cols`` (F,W) and ``t_rows`` (F,H).

    Ray-plane intersection: face plane n.p = d0 in camera space, pixel ray p = t (rx, ry, 1).
    n is the face's outward world axis rotated into the camera: x faces (c, 0, s), y faces
    (0, 1, 0), z faces (-s, 0, c), times the face's sign; so t depends on the column for x/z
    faces (use ``t_cols``) and on the row for y faces (``t_rows``). d0 < 0 because the camera is
    on the outer side. Depths are clipped to the face's depth range ``[zmin, zmax]`` (F,).
    """
    axis = np.array(_FACE_AXIS)[face_idx]
    sign = np.array(_FACE_SIGN)[face_idx]
    plane = np.where(sign > 0, bmax[box_idx, axis], bmin[box_idx, axis])
    d0 = sign * (plane - cam[axis])
    nx = np.select([axis == 0, axis == 2], [c, -s], 0.0) * sign
    nz = np.select([axis == 0, axis == 2], [s, c], 0.0) * sign
    den_cols = nx[:, None] * rx[None, :] + nz[:, None]  # (F,W), used by x/z faces
    den_rows = sign[:, None] * ry[None, :]  # (F,H), used by y faces
    with np.errstate(divide="ignore", invalid="ignore"):
        # Misses (den >= 0) only arise numerically at polygon edges; the clip to the polygon's
        # depth range also bounds that.
        t_cols = np.where(den_cols < 0.0, d0[:, None] / den_cols, np.inf)
        t_rows = np.where(den_rows < 0.0, d0[:, None] / den_rows, np.inf)
    t_cols = np.clip(t_cols, zmin[:, None], zmax[:, None])
    t_rows = np.clip(t_rows, zmin[:, None], zmax[:, None])
    return t_cols, t_rows


def _face_colours(tids: np.ndarray, box_idx: np.ndarray, face_idx: np.ndarray) -> np.ndarray:
    """(F,3) uint8 colour of each face: its box's type colour times the face's shade."""
    base = np.array([type_colour(t) for t in tids.tolist()], dtype=np.float64)
    colours = np.round(base[:, None, :] * FACE_SHADE[None, :, None]).astype(np.uint8)  # (N,6,3)
    return colours[box_idx, face_idx]


def render_view(
    box_min: np.ndarray,
    box_max: np.ndarray,
    type_ids: np.ndarray,
    x: float,
    z: float,
    heading_deg: float,
    camera: CameraConfig = CameraConfig(),  # noqa: B008 - frozen, so a shared default is safe
) -> tuple[np.ndarray, np.ndarray]:
    """Render the egocentric view of a set of axis-aligned boxes.

    Args:
        box_min, box_max: (N,3) float world-space AABB corners (x, y, z metres, y up).
        type_ids: (N,) int object-type index per box, coloured with :func:`type_colour`.
        x, z: agent position in metres; the camera is at ``(x, camera.camera_height, z)``.
        heading_deg: yaw in degrees, AI2-THOR convention (0 -> +z, 90 -> +x).
        camera: intrinsics and clipping planes.

    Returns:
        rgb: (H,W,3) uint8 image, image right = agent's right, image up = +y.
        depth: (H,W) float32 metres along the optical axis, ``camera.max_depth`` where no box is
            hit (boxes beyond ``max_depth`` are not drawn).
    """
    bmin = np.asarray(box_min, dtype=np.float64).reshape(-1, 3)
    bmax = np.asarray(box_max, dtype=np.float64).reshape(-1, 3)
    tids = np.asarray(type_ids, dtype=np.int64).reshape(-1)
    if not len(bmin) == len(bmax) == len(tids):
        raise ValueError(f"mismatched lengths {len(bmin)}, {len(bmax)}, {len(tids)}")
    bg_rgb, bg_depth, rx, ry = _background(camera)
    rgb, zbuf = bg_rgb.copy(), bg_depth.copy()
    if len(bmin) == 0:
        return rgb, zbuf
    cam = np.array([x, camera.camera_height, z], dtype=np.float64)
    s, c = math.sin(math.radians(heading_deg)), math.cos(math.radians(heading_deg))
    xc, yc, zc = _camera_space(bmin, bmax, cam, s, c)
    box_idx, face_idx = _front_faces(bmin, bmax, cam, xc, yc, zc, camera)
    if len(box_idx) == 0:
        return rgb, zbuf

    polys = _face_polygons(xc, yc, zc, box_idx, face_idx, camera)
    pu, pv, pz = polys[..., 0], polys[..., 1], polys[..., 2]
    with np.errstate(invalid="ignore"):  # inf polygons of fully clipped faces
        lo_rows, hi_rows, area2 = _row_spans(pu, pv, _pixel_centres(camera.height))
    zmin, zmax = np.maximum(pz.min(axis=1), camera.near), pz.max(axis=1)
    x0, x1, y0, y1 = _face_rois(pu, pv, camera.width, camera.height)
    draw = (x0 < x1) & (y0 < y1) & (np.abs(area2) > 1e-9) & (zmin < camera.max_depth)
    t_cols, t_rows = _face_depths(bmin, bmax, cam, s, c, box_idx, face_idx, rx, ry, zmin, zmax)
    face_col = _face_colours(tids, box_idx, face_idx)

    # z-test per face inside its ROI: the only per-face Python work.
    cols_px = _pixel_centres(camera.width)
    is_y = (np.array(_FACE_AXIS)[face_idx] == 1).tolist()
    rois = np.stack([x0, x1, y0, y1], axis=1)
    for i in np.nonzero(draw)[0].tolist():
        a0, a1, b0, b1 = (int(q) for q in rois[i])
        cols = cols_px[a0:a1]
        mask = (cols >= lo_rows[i, b0:b1, None]) & (cols <= hi_rows[i, b0:b1, None])
        t = t_rows[i, b0:b1, None] if is_y[i] else t_cols[i, None, a0:a1]
        t = np.broadcast_to(t, mask.shape)
        zroi = zbuf[b0:b1, a0:a1]
        upd = mask & (t < zroi)
        zroi[upd] = t[upd]
        rgb[b0:b1, a0:a1][upd] = face_col[i]
    return rgb, zbuf
