"""The shipped scenes: contents, loader errors, and fidelity to the raw recording."""

from __future__ import annotations

import gzip
import json
import shutil

import numpy as np
import pytest
from shared_data import RAW, needs_raw

from sb3_essgg.scenes import (
    OBJECT_TYPES,
    RELATION_TYPES,
    SPLITS,
    SceneFormatError,
    list_scenes,
    load_scene,
    resolve_scenes,
)
from sb3_essgg.scenes.catalog import DATA_DIR
from sb3_essgg.scenes.pipeline.convert import convert_file, parse_viewpoint_key
from sb3_essgg.scenes.scene import read_scene_file, save_scene


def test_thirteen_kitchens_and_splits():
    assert len(list_scenes()) == 13
    assert list_scenes()[:3] == ["FloorPlan1", "FloorPlan2", "FloorPlan3"]
    assert len(SPLITS["train"]) == 10 and SPLITS["test"] == ("FloorPlan13", "FloorPlan14",
                                                             "FloorPlan15")
    assert set(SPLITS["all"]) == set(list_scenes())
    assert [s.name for s in resolve_scenes("test")] == list(SPLITS["test"])
    with pytest.raises(ValueError, match="twice"):
        resolve_scenes(["FloorPlan1", "FloorPlan1"])


def test_floorplan1_by_hand():
    s = load_scene("FloorPlan1")
    # README: 68 nodes, 124 edges of which 6 target the pseudo-node Wall, 162 positions,
    # 121 of 648 poses see nothing.
    assert (s.n_objects, s.n_edges, s.n_dropped_wall_edges, s.n_positions) == (68, 118, 6, 162)
    assert int(np.sum(np.diff(s.vis_indptr) == 0)) == 121
    objs, vals = s.visible(s.pose_index(-1.0, 1.0, 0))
    assert s.object_ids[objs].tolist() == ["GarbageCan|-01.94|00.00|+02.03"]
    assert vals.tolist() == [0.8666228700796479]
    i = s.object_ids.tolist().index("Apple|-00.47|+01.15|+00.48")
    j = s.object_ids.tolist().index("CounterTop|-00.08|+01.15|00.00")
    assert OBJECT_TYPES[s.object_types[i]] == "Apple"
    rels = {(a, b, RELATION_TYPES[t]) for (a, b), t in zip(s.edges.tolist(), s.edge_types,
                                                            strict=True)}
    assert {(i, j, "supported_by"), (j, i, "supports")} <= rels
    assert s.parent[i] == j  # the apple's first parent receptacle is the counter top
    assert s.position_index(-1.0, 1.0) >= 0 and s.position_index(-0.75, 1.0) == -1
    assert s.pose(s.pose_index(-1.0, 1.0, 270)) == (-1.0, 1.0, 270)


def test_every_scene_fits_default_capacities_and_allows_full_recall():
    for name in list_scenes():
        s = load_scene(name)
        assert s.n_objects <= 96 and s.n_edges <= 192
        assert int(np.diff(s.vis_indptr).max()) <= 96
        best = np.zeros(s.n_objects)
        np.maximum.at(best, s.vis_objects, s.vis_values)
        assert np.all(best >= 0.8), name  # README: every node reaches v ≥ 0.8 somewhere


def test_scenes_are_immutable():
    s = load_scene("FloorPlan2")
    assert load_scene("FloorPlan2") is s
    with pytest.raises(ValueError):
        s.vis_values[0] = 0.5
    with pytest.raises(AttributeError):
        s.name = "x"


def test_unknown_scene_lists_available():
    with pytest.raises(ValueError, match="unknown scene 'Kitchen9'.*FloorPlan1, FloorPlan2"):
        load_scene("Kitchen9")


def test_bad_files_name_file_and_field(tmp_path):
    src = DATA_DIR / "FloorPlan4.scene.npz"
    with pytest.raises(SceneFormatError, match="does not exist"):
        read_scene_file(tmp_path / "none.scene.npz")
    trunc = tmp_path / "trunc.scene.npz"
    trunc.write_bytes(src.read_bytes()[:5000])
    with pytest.raises(SceneFormatError, match="trunc.scene.npz.*truncated or corrupt"):
        read_scene_file(trunc)
    garbage = tmp_path / "garbage.scene.npz"
    garbage.write_bytes(b"not a zip file at all")
    with pytest.raises(SceneFormatError, match="garbage.scene.npz"):
        load_scene(garbage)

    arrays = dict(np.load(src))
    def write(name, **changes):
        a = {k: v for k, v in {**arrays, **changes}.items() if v is not None}
        path = tmp_path / name
        np.savez(path, **a)
        return path

    with pytest.raises(SceneFormatError, match="missing field 'vis_values'"):
        read_scene_file(write("a.scene.npz", vis_values=None))
    with pytest.raises(SceneFormatError, match="'format_version' is 99"):
        read_scene_file(write("b.scene.npz", format_version=np.array(99)))
    with pytest.raises(SceneFormatError, match="'edges'.*node indices"):
        read_scene_file(write("c.scene.npz", edges=arrays["edges"] + 500))
    with pytest.raises(SceneFormatError, match="'vis_indptr'"):
        read_scene_file(write("d.scene.npz", vis_indptr=arrays["vis_indptr"][:-1]))
    with pytest.raises(SceneFormatError, match="'positions'.*dtype"):
        read_scene_file(write("e.scene.npz", positions=arrays["positions"].astype(str)))


def test_save_load_round_trip(tmp_path):
    s = load_scene("FloorPlan11")
    path = save_scene(s, tmp_path / "copy.scene.npz")
    t = load_scene(path)
    assert t.name == s.name and t is not s
    for k, v in s.to_arrays().items():
        np.testing.assert_array_equal(t.to_arrays()[k], v, err_msg=k)
    assert not list(tmp_path.glob(".*tmp"))  # atomic write leaves no temporary file


def test_viewpoint_key_parsing():
    assert parse_viewpoint_key("{'x': -1.0, 'z': 1.25}_90") == (-1.0, 1.25, 90)
    with pytest.raises(ValueError, match="HEADING"):
        parse_viewpoint_key("(-1.0, 1.25)_90")


@needs_raw
@pytest.mark.parametrize("name", list_scenes())
def test_shipped_scene_equals_raw_recording(name):
    """The committed conversion is what the converter gives and says what the raw file says."""
    raw = json.loads(gzip.open(RAW / f"{name}.json.gz").read())
    s = load_scene(name)
    fresh = convert_file(RAW / f"{name}.json.gz")
    for k, v in fresh.to_arrays().items():
        np.testing.assert_array_equal(s.to_arrays()[k], v, err_msg=k)
    ids = s.object_ids.tolist()
    assert ids == [n["object_id"] for n in raw["nodes"]]
    non_wall = [e for e in raw["edges"] if "Wall" not in (e["source"], e["target"])]
    assert s.n_dropped_wall_edges == len(raw["edges"]) - len(non_wall)
    assert [(ids[a], ids[b], RELATION_TYPES[t]) for (a, b), t in
            zip(s.edges.tolist(), s.edge_types.tolist(), strict=True)] == [
        (e["source"], e["target"], e["relation"]) for e in non_wall]
    for key, entries in raw["viewpoint_to_objects"].items():
        objs, vals = s.visible(s.pose_index(*parse_viewpoint_key(key)))
        assert [(ids[o], v) for o, v in zip(objs.tolist(), vals.tolist(), strict=True)] == [
            next(iter(e.items())) for e in entries], key


@needs_raw
def test_converter_rejects_bad_records(tmp_path):
    raw = json.loads(gzip.open(RAW / "FloorPlan4.json.gz").read())
    raw["edges"].append({"source": "Ghost|1", "target": raw["nodes"][0]["object_id"],
                         "relation": "on"})
    bad = tmp_path / "FloorPlan4.json.gz"
    with gzip.open(bad, "wt") as fh:
        json.dump(raw, fh)
    with pytest.raises(SceneFormatError, match=r"edges\[\d+\]\.source.*Ghost"):
        convert_file(bad)
    shutil.copy(RAW / "FloorPlan4.json.gz", tmp_path / "ok.json.gz")
    (tmp_path / "cut.json.gz").write_bytes((RAW / "FloorPlan4.json.gz").read_bytes()[:999])
    with pytest.raises(SceneFormatError, match="cut.json.gz"):
        convert_file(tmp_path / "cut.json.gz")
