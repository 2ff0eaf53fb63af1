"""Tests for the top-down episode image (synthetic scenes only)."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

from sb3_essgg.scenes.drawing import top_down as td
from sb3_essgg.scenes.drawing.top_down import top_down

GRID = np.arange(-2.0, 2.01, 0.25)
CELLS = np.array([(x, z) for x in GRID for z in GRID])  # 4 m x 4 m reachable square
# A room-sized "Floor" box, an object at +x (type 1) and one at +z (type 2).
BMIN = np.array([[-3.0, -0.1, -3.0], [1.0, 0.0, -0.3], [-0.3, 0.0, 1.0]])
BMAX = np.array([[3.0, 0.0, 3.0], [1.6, 1.0, 0.3], [0.3, 1.0, 1.6]])
TIDS = np.array([0, 1, 2])
TRAJ = [(-1.5, -1.5, 0.0), (-1.5, -1.25, 0.0), (-1.5, -1.0, 90.0), (-1.0, -1.0, 90.0)]


def colour_mask(img: np.ndarray, rgb: tuple[int, int, int]) -> np.ndarray:
    return np.all(img == np.array(rgb, np.uint8), axis=-1)


def centroid(mask: np.ndarray) -> tuple[float, float]:
    rows, cols = np.nonzero(mask)
    assert len(rows), "colour not found"
    return float(cols.mean()), float(rows.mean())


def test_image_size_and_dtype():
    img = top_down(BMIN, BMAX, TIDS, CELLS, TRAJ, legend=False)
    # Floor (6 m) + 2 x 0.5 m margin = 7 m at 80 px/m.
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.shape[:2] == (7 * 80 + 1, 7 * 80 + 1)
    small = top_down(BMIN, BMAX, TIDS, CELLS, TRAJ, pixels_per_metre=20, legend=False)
    assert small.shape[:2] == (7 * 20 + 1, 7 * 20 + 1)


def test_large_extent_is_capped():
    far = np.array([[0.0, 0.0, 0.0], [500.0, 0.0, 0.0]])
    img = top_down(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, int), far, [], legend=False)
    assert max(img.shape[:2]) <= td.MAX_SIDE + 1


def test_orientation_x_right_z_up_and_seen_colours():
    img = top_down(BMIN, BMAX, TIDS, CELLS, [], seen=np.array([False, True, False]), legend=False)
    seen_x, seen_row = centroid(colour_mask(img, td._SEEN_FILL))  # object at +x, seen
    unseen_x, unseen_row = centroid(colour_mask(img, td._UNSEEN_FILL))  # object at +z, unseen
    h, w = img.shape[:2]
    assert seen_x > w / 2 + 60 and abs(seen_row - h / 2) < 5  # +x -> right of centre
    assert unseen_row < h / 2 - 60 and abs(unseen_x - w / 2) < 5  # +z -> above centre


def test_huge_footprint_is_outlined_not_filled():
    img = top_down(BMIN, BMAX, TIDS, CELLS, [], legend=False)
    fill = colour_mask(img, td._UNSEEN_FILL)
    # Only the two small 0.6 m x 0.6 m objects are filled (about 48 x 48 px each).
    assert fill.sum() < 2 * 50 * 50
    assert colour_mask(img, td._HUGE_EDGE).sum() > 4 * 6 * 80 * 0.9  # floor outline drawn
    # The reachable grid under the floor stays visible.
    assert colour_mask(img, td._CELL).sum() > 0.5 * len(CELLS) * 18 * 18


def test_trajectory_markers_change_pixels():
    empty = top_down(BMIN, BMAX, TIDS, CELLS, [], legend=False)
    img = top_down(BMIN, BMAX, TIDS, CELLS, TRAJ, legend=False)
    assert not np.array_equal(empty, img)
    start_x, start_row = centroid(colour_mask(img, td._START))
    end_x, end_row = centroid(colour_mask(img, td._END))
    assert not colour_mask(empty, td._START).any() and not colour_mask(empty, td._END).any()
    # Start at (-1.5, -1.5), end at (-1.0, -1.0): the end is right of and above the start.
    assert end_x - start_x == pytest.approx(0.5 * 80, abs=2)
    assert start_row - end_row == pytest.approx(0.5 * 80, abs=2)
    assert colour_mask(img, td._PATH).sum() > 0.5 * 80  # polyline and heading arrows


def test_single_pose_trajectory():
    img = top_down(BMIN, BMAX, TIDS, CELLS, [(0.0, 0.0, 45.0)], legend=False)
    assert colour_mask(img, td._END).any()  # end marker drawn over the start marker


def test_title_adds_banner():
    plain = top_down(BMIN, BMAX, TIDS, CELLS, TRAJ, legend=False)
    titled = top_down(BMIN, BMAX, TIDS, CELLS, TRAJ, title="FloorPlan1 episode 3", legend=False)
    assert titled.shape[0] > plain.shape[0] and titled.shape[1] == plain.shape[1]
    banner = titled[: titled.shape[0] - plain.shape[0]]
    assert (banner.min(axis=-1) < 128).any()  # text was drawn
    assert np.array_equal(titled[banner.shape[0] :], plain)


def test_writes_png_atomically(tmp_path):
    out = tmp_path / "sub" / "episode.png"
    img = top_down(BMIN, BMAX, TIDS, CELLS, TRAJ, path=out, legend=False)
    back = cv2.imread(str(out), cv2.IMREAD_COLOR)
    assert back is not None
    assert np.array_equal(back[..., ::-1], img)  # PNG is lossless; file is BGR
    assert os.listdir(out.parent) == ["episode.png"]  # no temporary file left behind


def test_failed_replace_keeps_old_file(tmp_path, monkeypatch):
    out = tmp_path / "episode.png"
    out.write_bytes(b"old")

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(td.os, "replace", boom)
    with pytest.raises(OSError):
        top_down(BMIN, BMAX, TIDS, CELLS, TRAJ, path=out, legend=False)
    assert out.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["episode.png"]


def test_empty_inputs_and_bad_seen():
    img = top_down(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, int), np.zeros((0, 2)), [],
                   legend=False)
    assert img.ndim == 3 and img.shape[0] > 0 and img.shape[1] > 0
    with pytest.raises(ValueError):
        top_down(BMIN, BMAX, TIDS, CELLS, TRAJ, seen=np.array([True]), legend=False)


def test_legend_scale_bar_and_recall_panel():
    plain = top_down(BMIN, BMAX, TIDS, CELLS, TRAJ, legend=False)
    full = top_down(BMIN, BMAX, TIDS, CELLS, TRAJ)
    with_recall = top_down(BMIN, BMAX, TIDS, CELLS, TRAJ, recalls=[0.1, 0.4, 0.5, 0.9])
    assert full.shape[0] > plain.shape[0] and full.shape[1] == plain.shape[1]
    np.testing.assert_array_equal(full[: plain.shape[0]], plain)  # the map is unchanged
    panel = full[plain.shape[0]:]
    assert (panel != 255).any(axis=2).mean() > 0.02  # symbols, text and the 1 m bar
    assert with_recall.shape[0] > full.shape[0]
    curve = with_recall[full.shape[0]:]
    green = (curve[..., 1] > 100) & (curve[..., 0] < 80) & (curve[..., 2] < 80)
    assert green.sum() > 20  # the recall polyline is drawn
