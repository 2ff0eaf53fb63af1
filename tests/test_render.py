"""Tests for the schematic box renderer and its cache (synthetic scenes only)."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_essgg.scenes.drawing.render import (
    FACE_SHADE,
    CameraConfig,
    render_view,
    type_colour,
)
from sb3_essgg.scenes.drawing.render_cache import RenderCache

CAM = CameraConfig()
EYE = CAM.camera_height


def boxes(*specs: tuple[tuple[float, float, float], tuple[float, float, float]]):
    """(centre, size) pairs -> (box_min, box_max) arrays (N,3)."""
    centres = np.array([s[0] for s in specs], dtype=float)
    sizes = np.array([s[1] for s in specs], dtype=float)
    return centres - sizes / 2, centres + sizes / 2


def shade(type_index: int, face: int) -> np.ndarray:
    """Expected colour of face ``face`` (+x, -x, +y, -y, +z, -z) of a box of that type."""
    return np.round(np.array(type_colour(type_index)) * FACE_SHADE[face]).astype(np.uint8)


def background(camera: CameraConfig = CAM) -> tuple[np.ndarray, np.ndarray]:
    return render_view(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, int), 0, 0, 0, camera)


def drawn(rgb: np.ndarray, depth: np.ndarray, camera: CameraConfig = CAM) -> np.ndarray:
    """(H,W) bool: pixels where some box was hit."""
    return depth < camera.max_depth


def centre_px(img: np.ndarray) -> np.ndarray:
    return img[img.shape[0] // 2, img.shape[1] // 2]


def test_box_straight_ahead_centre_colour_and_depth():
    bmin, bmax = boxes(((0.0, EYE, 3.0), (1.0, 1.0, 1.0)))
    rgb, depth = render_view(bmin, bmax, [7], 0.0, 0.0, 0.0)
    assert rgb.shape == (224, 224, 3) and rgb.dtype == np.uint8
    assert depth.shape == (224, 224) and depth.dtype == np.float32
    # Only the -z face (the one facing the camera) is visible; it sits at z = 2.5.
    assert np.array_equal(centre_px(rgb), shade(7, 5))
    assert centre_px(depth) == pytest.approx(2.5, abs=1e-5)
    # A 1 m face at 2.5 m with f = 112 px spans about 45 px around the centre.
    cols = np.nonzero(drawn(rgb, depth)[112])[0]
    assert 40 <= len(cols) <= 48 and abs(cols.mean() - 111.5) < 1.0


def test_facing_away_shows_only_background():
    bmin, bmax = boxes(((0.0, EYE, 3.0), (1.0, 1.0, 1.0)))
    rgb, depth = render_view(bmin, bmax, [7], 0.0, 0.0, 180.0)
    bg_rgb, bg_depth = background()
    assert np.array_equal(rgb, bg_rgb)
    assert np.all(depth == CAM.max_depth) and np.array_equal(depth, bg_depth)


def test_background_is_a_gradient_not_black():
    rgb, depth = background()
    assert rgb.min() > 0
    assert rgb[0].mean() > rgb[-1].mean()  # lighter above the horizon than below
    assert len(np.unique(rgb[:, 0, 0])) > 10  # varies with the row
    assert np.all(rgb == rgb[:, :1])  # constant along a row


def test_occlusion_near_box_wins():
    bmin, bmax = boxes(((0.0, EYE, 2.0), (0.5, 0.5, 0.5)), ((0.0, EYE, 5.0), (3.0, 3.0, 1.0)))
    for order in ([0, 1], [1, 0]):  # drawing order must not matter
        rgb, depth = render_view(bmin[order], bmax[order], np.array([3, 11])[order], 0, 0, 0)
        assert np.array_equal(centre_px(rgb), shade(3, 5))
        assert centre_px(depth) == pytest.approx(1.75, abs=1e-5)
        # Beside the small box the far box's -z face (z = 4.5) is visible.
        assert np.array_equal(rgb[112, 85], shade(11, 5))
        assert depth[112, 85] == pytest.approx(4.5, abs=1e-5)


@pytest.mark.parametrize(
    ("centre", "heading", "where"),
    [
        ((1.5, EYE, 3.0), 0.0, "right"),  # +x is to the right at heading 0
        ((-1.5, EYE, 3.0), 0.0, "left"),
        ((3.0, EYE, 0.0), 90.0, "centre"),  # heading 90 looks along +x
        ((3.0, EYE, -1.5), 90.0, "right"),  # looking +x, -z is to the right
        ((0.0, EYE, -3.0), 180.0, "centre"),
        ((-3.0, EYE, 0.0), 270.0, "centre"),
        ((1.5, EYE, -3.0), 180.0, "left"),
    ],
)
def test_left_right_convention(centre, heading, where):
    bmin, bmax = boxes((centre, (0.5, 0.5, 0.5)))
    rgb, depth = render_view(bmin, bmax, [1], 0.0, 0.0, heading)
    cols = np.nonzero(drawn(rgb, depth).any(axis=0))[0]
    assert len(cols) > 0
    mean = cols.mean()
    if where == "right":
        assert mean > 140
    elif where == "left":
        assert mean < 84
    else:
        assert abs(mean - 111.5) < 2


def test_image_up_is_plus_y_and_top_face_visible_from_above():
    bmin, bmax = boxes(((0.0, EYE + 0.8, 3.0), (0.5, 0.4, 0.5)), ((0.0, 0.4, 3.0), (0.5, 0.8, 0.5)))
    rgb, depth = render_view(bmin, bmax, [5, 9], 0.0, 0.0, 0.0)
    rows_high = np.nonzero(drawn(rgb, depth)[:, 112] & np.all(rgb[:, 112] == shade(5, 5), -1))[0]
    assert len(rows_high) and rows_high.max() < 112  # the raised box is in the upper half
    # The low box shows its top (+y) face, brightest shade, below the horizon.
    assert (np.all(rgb[112:] == shade(9, 2), axis=-1)).sum() > 10
    assert not (np.all(rgb[:112] == shade(9, 2), axis=-1)).any()


def test_near_plane_clipping_gives_finite_depth():
    # A table-like box the agent stands over (top 0.1 m below the eye, extending behind it), a
    # face 2 cm in front of the camera (inside the near plane) and a far reference box.
    bmin, bmax = boxes(
        ((0.0, 0.7, 0.0), (1.0, 1.4, 2.0)),
        ((0.0, EYE, 1.02), (0.6, 0.6, 2.0)),
        ((0.0, EYE, 6.0), (8.0, 8.0, 1.0)),
    )
    for heading in (0.0, 37.0, 90.0, 180.0):
        rgb, depth = render_view(bmin, bmax, [2, 4, 6], 0.0, 0.0, heading)
        assert np.all(np.isfinite(depth))
        hit = drawn(rgb, depth)
        assert np.all(depth[hit] >= CAM.near - 1e-6)
        assert np.all(depth[~hit] == CAM.max_depth)
        # The table top is always visible below the horizon, never above it.
        top = np.all(rgb == shade(2, 2), axis=-1)
        assert top[150:].any() and not top[:112].any()
    rgb, depth = render_view(bmin, bmax, [2, 4, 6], 0.0, 0.0, 0.0)
    # The 2 cm-near face is clipped away entirely; the far box is seen through it.
    assert centre_px(depth) == pytest.approx(5.5, abs=1e-5)


def test_box_containing_camera_is_skipped():
    bmin, bmax = boxes(((0.0, 1.0, 0.0), (2.0, 2.0, 2.0)), ((0.0, EYE, 4.0), (1.0, 1.0, 1.0)))
    rgb, depth = render_view(bmin, bmax, [1, 2], 0.0, 0.0, 0.0)
    assert centre_px(depth) == pytest.approx(3.5, abs=1e-5)
    assert not np.all(rgb == shade(1, 4), axis=-1).any()  # no wall of the containing box


def test_non_square_image_uses_horizontal_fov():
    cam = CameraConfig(width=160, height=90, fov_deg=90.0)
    bmin, bmax = boxes(((0.0, EYE, 3.0), (1.0, 1.0, 1.0)))
    rgb, depth = render_view(bmin, bmax, [7], 0.0, 0.0, 0.0, cam)
    assert rgb.shape == (90, 160, 3) and depth.shape == (90, 160)
    assert depth[45, 80] == pytest.approx(2.5, abs=1e-5)
    hit = drawn(rgb, depth, cam)
    # Square pixels: f = 80 px, so the face is 32 px wide and 32 px tall.
    assert hit[45].sum() == pytest.approx(32, abs=1)
    assert hit[:, 80].sum() == pytest.approx(32, abs=1)


def _ray_cast_depth(bmin, bmax, x, z, heading, cam):
    """Reference: per-pixel ray/AABB slab test through pixel centres (slow, small images)."""
    f = cam.focal
    rx = (np.arange(cam.width) + 0.5 - cam.width / 2) / f
    ry = -(np.arange(cam.height) + 0.5 - cam.height / 2) / f
    s, c = np.sin(np.radians(heading)), np.cos(np.radians(heading))
    gx, gy = np.meshgrid(rx, ry)
    # Ray direction with unit forward component, so the hit parameter is the optical depth.
    d = np.stack([gx * c + s, gy, -gx * s + c], axis=-1)[..., None, :]
    o = np.array([x, cam.camera_height, z])
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (bmin - o) / d, (bmax - o) / d
    t_in = np.nanmax(np.minimum(t1, t2), axis=-1)
    t_out = np.nanmin(np.maximum(t1, t2), axis=-1)
    inside = np.all((bmin < o) & (o < bmax), axis=1)
    hit = (t_in <= t_out) & (t_in >= cam.near) & (t_in < cam.max_depth) & ~inside
    return np.where(hit, t_in, cam.max_depth).min(axis=-1)


def test_depth_matches_reference_ray_caster():
    rng = np.random.default_rng(123)
    cam = CameraConfig(width=48, height=36, fov_deg=75.0)
    for _ in range(12):
        n = 30
        centre = np.c_[rng.uniform(-3, 3, n), rng.uniform(0.1, 2.5, n), rng.uniform(-3, 3, n)]
        half = rng.uniform(0.05, 0.8, (n, 3))
        bmin, bmax = centre - half, centre + half
        x, z, heading = rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0, 360)
        _, depth = render_view(bmin, bmax, np.arange(n), x, z, heading, cam)
        ref = _ray_cast_depth(bmin, bmax, x, z, heading, cam)
        assert np.mean(np.abs(depth - ref) > 1e-3) <= 0.002  # allow a rare exact-edge tie


def test_rendering_is_deterministic():
    rng = np.random.default_rng(0)
    centre = np.c_[rng.uniform(-3, 3, 70), rng.uniform(0.1, 2.0, 70), rng.uniform(-3, 3, 70)]
    half = rng.uniform(0.05, 0.6, (70, 3))
    tids = rng.integers(0, 64, 70)
    a = render_view(centre - half, centre + half, tids, 0.3, -0.2, 45.0)
    b = render_view(centre - half, centre + half, tids, 0.3, -0.2, 45.0)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert drawn(*a).mean() > 0.3  # the scene is not trivially empty


def test_type_colour_fixed_and_distinct():
    colours = [type_colour(i) for i in range(64)]
    assert len(set(colours)) == 64
    arr = np.array(colours, dtype=float)
    assert arr.min() >= 0 and arr.max() <= 255
    dist = np.linalg.norm(arr[:, None] - arr[None], axis=-1) + np.eye(64) * 1e9
    assert dist.min() > 20
    # Pinned values: the palette must not change between runs, processes or releases.
    assert type_colour(0) == (242, 36, 36)
    assert type_colour(1) == (109, 148, 242)
    assert type_colour(63) == (184, 83, 121)
    assert all(isinstance(ch, int) for ch in type_colour(5))
    with pytest.raises(ValueError):
        type_colour(-1)


def test_camera_config_validation():
    with pytest.raises(ValueError):
        CameraConfig(fov_deg=180.0)
    with pytest.raises(ValueError):
        CameraConfig(near=0.0)
    assert CameraConfig().focal == pytest.approx(112.0)
    assert hash(CameraConfig()) == hash(CameraConfig())  # usable in cache keys


def _fake_view(value: int, size: int = 8):
    return np.full((size, size, 3), value, np.uint8), np.full((size, size), value, np.float32)


def test_render_cache_hits_misses_and_read_only():
    cache = RenderCache()
    calls = []

    def fn():
        calls.append(1)
        return _fake_view(3)

    rgb, depth = cache.get_or_render(("s", 0), fn)
    rgb2, depth2 = cache.get_or_render(("s", 0), fn)
    assert len(calls) == 1 and cache.misses == 1 and cache.hits == 1
    assert rgb2 is rgb and depth2 is depth
    assert not rgb.flags.writeable and not depth.flags.writeable
    with pytest.raises(ValueError):
        rgb[0, 0, 0] = 1
    assert len(cache) == 1 and ("s", 0) in cache
    assert cache.nbytes == rgb.nbytes + depth.nbytes
    cache.clear()
    assert len(cache) == 0 and cache.nbytes == 0


def test_render_cache_evicts_least_recently_used():
    entry = sum(a.nbytes for a in _fake_view(0))
    cache = RenderCache(max_bytes=3 * entry)
    for k in range(3):
        cache.get_or_render(k, lambda k=k: _fake_view(k))
    cache.get_or_render(0, lambda: _fake_view(99))  # touch 0, so 1 is now the oldest
    cache.get_or_render(3, lambda: _fake_view(3))
    assert len(cache) == 3 and cache.nbytes <= cache.max_bytes
    assert 1 not in cache and all(k in cache for k in (0, 2, 3))
    assert cache.get_or_render(0, lambda: _fake_view(99))[0][0, 0, 0] == 0  # still the old one
    big = RenderCache(max_bytes=entry - 1)
    rgb, _ = big.get_or_render("x", lambda: _fake_view(5))
    assert rgb[0, 0, 0] == 5 and len(big) == 0 and big.nbytes == 0


def test_render_cache_with_real_views():
    bmin, bmax = boxes(((0.0, EYE, 3.0), (1.0, 1.0, 1.0)))
    cache = RenderCache(max_bytes=2 * (224 * 224 * 3 + 224 * 224 * 4))
    for pose in [0, 1, 2, 0, 1, 2]:
        cache.get_or_render(("k", pose, CAM), lambda p=pose: render_view(bmin, bmax, [1], 0, 0, p))
        assert cache.nbytes <= cache.max_bytes
    assert cache.misses == 6 and cache.hits == 0  # cyclic access over 3 keys, capacity 2
