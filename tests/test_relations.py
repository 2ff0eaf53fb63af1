"""Soft visibility (eq. 13–14) and the relation rules, by hand and against the raw recordings."""

from __future__ import annotations

import ast
import math
import re
import warnings
from dataclasses import replace

import numpy as np
import pytest
from shared_data import RAW, needs_raw

from sb3_essgg.scenes.pipeline.relations import (
    DEFAULT_RULES,
    THESIS_VISIBILITY,
    Agreement,
    extract_relations,
    load_record,
    measure_agreement,
    placement_relation,
    record_frames,
    recorded_visibility_params,
    s_max_of,
    soft_visibility,
    soft_visibility_distance,
    union_relations,
)


def obj(oid: str, kind: str, center=(0.0, 0.0, 0.0), size=(0.1, 0.1, 0.1), parent=None,
        materials=(), visible=True) -> dict:
    """A minimal AI2-THOR object dict (position = AABB centre)."""
    c = dict(zip("xyz", center, strict=True))
    return {"objectId": oid, "objectType": kind, "position": dict(c), "visible": visible,
            "axisAlignedBoundingBox": {"center": c, "size": dict(zip("xyz", size, strict=True))},
            "parentReceptacles": [parent] if parent else None,
            "salientMaterials": list(materials)}


COUNTER = obj("CounterTop|1", "CounterTop", (0.0, 0.90, 0.0), (2.0, 0.02, 1.0))


def rels(*objects, rules=DEFAULT_RULES) -> set[tuple[str, str, str]]:
    out = extract_relations(list(objects), rules)
    assert len(out) == len(set(out)), "duplicates"
    return set(out)


# -- eq. 13–14 ------------------------------------------------------------------------------------

def test_soft_visibility_by_hand():
    assert soft_visibility(3.5, 0.5) == pytest.approx(0.5)  # d = c for the reference size
    assert soft_visibility(4.25, 1.0) == pytest.approx(0.5)  # c = 3.5 + 1.5 (1.0 − 0.5)
    assert soft_visibility(2.5, 0.5) == pytest.approx(1 / (1 + math.exp(-1.0)))
    assert soft_visibility(3.5, 0.5, sigma=1.5, c_base=2.9) == pytest.approx(
        1 / (1 + math.exp(1.5 * 0.6)))
    assert isinstance(soft_visibility(1.0, 0.2), float)


def test_soft_visibility_is_vectorised_monotone_and_favours_large_objects():
    d = np.linspace(0.0, 12.0, 50)
    v = soft_visibility(d, 0.3)
    assert v.shape == (50,) and np.all(np.diff(v) < 0) and np.all((v > 0) & (v < 1))
    small, large = soft_visibility(d, 0.1), soft_visibility(d, 2.0)
    assert np.all(large > small)
    grid = soft_visibility(d[:, None], np.array([0.1, 0.5, 2.0])[None, :])
    assert grid.shape == (50, 3) and np.all(np.diff(grid, axis=1) > 0)


def test_soft_visibility_far_away_is_zero_without_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert soft_visibility(1e4, 0.1) == 0.0


def test_soft_visibility_distance_inverts():
    d = np.array([0.3, 2.0, 5.5, 9.0])
    s = np.array([0.05, 0.5, 1.2, 3.0])
    for params in (THESIS_VISIBILITY, {"sigma": 1.5, "c_base": 2.9}):
        back = soft_visibility_distance(soft_visibility(d, s, **params), s, **params)
        np.testing.assert_allclose(back, d, atol=1e-9)


# -- the rules, by hand ---------------------------------------------------------------------------

def test_support_and_placement():
    apple = obj("Apple|1", "Apple", (0.2, 0.92, 0.1))  # Δy 0.02: support and placement
    mug = obj("Mug|1", "Mug", (-0.5, 1.10, 0.0))  # Δy 0.2: placement only
    assert rels(COUNTER, apple) == {
        ("Apple|1", "CounterTop|1", "supported_by"), ("CounterTop|1", "Apple|1", "supports"),
        ("Apple|1", "CounterTop|1", "on"), ("CounterTop|1", "Apple|1", "has_on_top")}
    assert rels(COUNTER, mug) == {("Mug|1", "CounterTop|1", "sitting_on"),
                                  ("CounterTop|1", "Mug|1", "has_on_top")}


@pytest.mark.parametrize("item", [
    obj("Apple|2", "Apple", (1.2, 0.92, 0.0)),  # footprint outside the counter
    obj("Apple|3", "Apple", (0.96, 0.92, 0.0)),  # 1 cm overhang
    obj("Apple|4", "Apple", (0.0, 0.86, 0.0)),  # Δy −0.04 < −0.03
    obj("Apple|5", "Apple", (0.0, 1.25, 0.0)),  # Δy 0.35 ≥ 0.3
    obj("Faucet|1", "Faucet", (0.0, 0.92, 0.0)),  # not a supportable item type
    obj("Apple|6", "Apple", (0.0, 0.92, 0.0), visible=False),
])
def test_no_support(item):
    assert rels(COUNTER, item) == set()


def test_readings_footprint_tolerance_and_gap():
    overhang = obj("Apple|3", "Apple", (0.96, 0.92, 0.0))
    assert ("Apple|3", "CounterTop|1", "supported_by") in rels(
        COUNTER, overhang, rules=replace(DEFAULT_RULES, footprint_tol=0.02))
    # bottom−top reading: apple bottom 0.87 − counter top 0.91 = −0.04 → no support
    assert rels(COUNTER, obj("Apple|1", "Apple", (0.2, 0.92, 0.1)),
                rules=replace(DEFAULT_RULES, dy_mode="gap")) == set()
    faucet = obj("Faucet|1", "Faucet", (0.0, 0.92, 0.0))
    assert ("Faucet|1", "CounterTop|1", "supported_by") in rels(
        COUNTER, faucet, rules=replace(DEFAULT_RULES, item_types=None))


def test_placement_subtypes():
    statue = obj("Statue|1", "Statue", materials=["Metal"])
    assert placement_relation(statue, "Shelf") == "standing_on"
    assert placement_relation(statue, "Floor") == "on"
    assert placement_relation(obj("Statue|2", "Statue", materials=["Stone"]), "Shelf") == "on"
    assert placement_relation(obj("Pillow|1", "Pillow", materials=["Fabric"]), "Sofa") == "lying_on"
    for kind in ("Mug", "Cup", "Pan", "Bottle"):
        assert placement_relation(obj("X|1", kind), "CounterTop") == "sitting_on"
    assert placement_relation(obj("Bread|1", "Bread"), "CounterTop") == "on"
    vase = obj("Vase|1", "Vase", (0.0, 1.0, 0.0), materials=["Ceramic"])
    assert ("Vase|1", "CounterTop|1", "standing_on") in rels(COUNTER, vase)


def test_wall_relations():
    assert rels(obj("Window|1", "Window")) == {("Window|1", "Wall", "embed_on"),
                                               ("Wall", "Window|1", "supports_embed_on")}
    assert rels(obj("LightSwitch|1", "LightSwitch")) == {
        ("LightSwitch|1", "Wall", "fixed_on"), ("Wall", "LightSwitch|1", "supports_fixed_on"),
        ("LightSwitch|1", "Wall", "attach_on"), ("Wall", "LightSwitch|1", "has_attachment")}
    assert ("Painting|1", "Wall", "hanging_on") in rels(obj("Painting|1", "Painting"))
    assert ("Wall", "Poster|1", "supports_pasting_on") in rels(obj("Poster|1", "Poster"))
    no_attach = replace(DEFAULT_RULES, wall_attachment=False)
    assert len(rels(obj("LightSwitch|1", "LightSwitch"), rules=no_attach)) == 2


def test_close_by_above_below():
    p = "CounterTop|+00,00|+00,90|+00,00"  # AI2-THOR comma id: grouping uses it as is
    a = obj("Bowl|1", "Bowl", (0.0, 1.0, 0.0), parent=p)
    b = obj("Knife|1", "Knife", (0.3, 1.0, 0.2), parent=p)
    assert rels(a, b) == {("Bowl|1", "Knife|1", "close_by"), ("Knife|1", "Bowl|1", "close_by")}
    assert rels(a, obj("Knife|2", "Knife", (0.3, 1.0, 0.2), parent="Sink|1")) == set()
    assert rels(a, obj("Knife|3", "Knife", (0.5, 1.0, 0.3), parent=p)) == set()  # 0.58 m
    assert rels(obj("Bowl|2", "Bowl"), obj("Knife|4", "Knife", (0.1, 0, 0))) == set()  # no parent
    egg = obj("Egg|1", "Egg", (0.05, 1.2, 0.0), parent=p)
    assert rels(a, egg) >= {("Egg|1", "Bowl|1", "above"), ("Bowl|1", "Egg|1", "below")}
    flat = obj("Egg|2", "Egg", (0.05, 1.03, 0.0), parent=p)  # gap 0.03 ≤ 0.05
    assert {r for _, _, r in rels(a, flat)} == {"close_by"}


def test_connects_to():
    c1 = obj("Cabinet|1", "Cabinet", (0.0, 0.5, 0.0), (0.5, 0.7, 0.6))
    c2 = obj("Cabinet|2", "Cabinet", (0.15, 0.5, 0.0), (0.5, 0.7, 0.6))
    assert rels(c1, c2) == {("Cabinet|1", "Cabinet|2", "connects_to"),
                            ("Cabinet|2", "Cabinet|1", "connects_to")}
    assert rels(c1, obj("Cabinet|3", "Cabinet", (0.25, 0.5, 0.0))) == set()
    assert rels(obj("Shelf|1", "Shelf"), obj("Shelf|2", "Shelf", (0.1, 0.0, 0.0))) != set()
    assert rels(obj("Stool|1", "Stool"), obj("Stool|2", "Stool", (0.1, 0.0, 0.0))) == set()


def test_attachments_and_parts():
    sink1, sink2 = obj("Sink|1", "Sink"), obj("Sink|2", "Sink", (0.05, 0.0, 0.0))
    faucet = obj("Faucet|1", "Faucet", (0.1, 0.0, 0.0))
    assert rels(faucet, sink1, sink2) == {("Faucet|1", "Sink|1", "attach_on"),
                                          ("Sink|1", "Faucet|1", "has_attachment")}
    every = replace(DEFAULT_RULES, first_match_only=False)
    assert ("Faucet|1", "Sink|2", "attach_on") in rels(faucet, sink1, sink2, rules=every)
    assert rels(obj("Faucet|2", "Faucet", (0.2, 0.0, 0.0)), sink1) == set()
    button = obj("Button|1", "Button", (0.0, 0.1, 0.0))
    assert ("CoffeeMachine|1", "Button|1", "has_attachment") in rels(
        button, obj("CoffeeMachine|1", "CoffeeMachine"))
    burner = obj("StoveBurner|1", "StoveBurner")
    assert rels(obj("StoveKnob|1", "StoveKnob", (0.0, 0.0, 0.2)), burner) == {
        ("StoveKnob|1", "StoveBurner|1", "part_of"), ("StoveBurner|1", "StoveKnob|1", "has_part")}
    assert len(rels(obj("StoveKnob|2", "StoveKnob", (0.0, 0.0, 0.1)), burner)) == 4  # + attach
    drawer = obj("Drawer|1", "Drawer", (0.0, 0.6, 0.25))
    cab = obj("Cabinet|1", "Cabinet", (0.0, 0.6, 0.0), (0.5, 0.7, 0.6))
    assert rels(drawer, cab) == {("Drawer|1", "Cabinet|1", "part_of"),
                                 ("Cabinet|1", "Drawer|1", "has_part")}
    assert rels(obj("Drawer|2", "Drawer", (0.0, 0.6, 0.35)), cab) == set()


def test_ids_lose_commas_and_union_keeps_first_seen_order():
    a = obj("Bowl|+00,10|+01,00|+00,00", "Bowl", (0.0, 1.0, 0.0), parent="P")
    b = obj("Knife|+00,30|+01,00|+00,00", "Knife", (0.3, 1.0, 0.0), parent="P")
    out = union_relations([[a, b], [COUNTER], [b, a], [obj("Window|1", "Window")]])
    assert out == [("Bowl|+00.10|+01.00|+00.00", "Knife|+00.30|+01.00|+00.00", "close_by"),
                   ("Knife|+00.30|+01.00|+00.00", "Bowl|+00.10|+01.00|+00.00", "close_by"),
                   ("Window|1", "Wall", "embed_on"), ("Wall", "Window|1", "supports_embed_on")]
    assert extract_relations([]) == []


def test_agreement_arithmetic():
    a = Agreement(n_predicted=10, n_shipped=8, n_common=8)
    assert a.precision == 0.8 and a.recall == 1.0
    assert Agreement(0, 0, 0).precision == 1.0


# -- against the raw recordings -------------------------------------------------------------------

@pytest.fixture(scope="module")
def records() -> dict[str, dict]:
    return {p.name.split(".")[0]: load_record(p) for p in sorted(RAW.glob("FloorPlan*.json.gz"))}


@pytest.mark.slow
@needs_raw
def test_reproduces_the_shipped_edges(records):
    """Measured: 12 of 13 scenes exactly (same edges, same order); FloorPlan9 misses 12 of 116.

    The 12 involve a Cup that fell out of a cabinet and a Mug that shifted during the recording:
    the raw file keeps one (first-seen) metadata per object, so their later relations cannot be
    re-derived from it.
    """
    assert len(records) == 13
    total = [0, 0, 0]
    for name, rec in records.items():
        a = measure_agreement(rec)
        total = [total[0] + a.n_predicted, total[1] + a.n_shipped, total[2] + a.n_common]
        assert a.precision == 1.0, name
        shipped = [(e["source"], e["target"], e["relation"]) for e in rec["edges"]]
        if name != "FloorPlan9":
            assert union_relations(record_frames(rec)) == shipped, name
            continue
        assert a.recall >= 104 / 116 - 1e-9
        missing = set(shipped) - set(union_relations(record_frames(rec)))
        moved = {"Cup|+01.18|+01.65|-00.75", "Mug|+01.43|+00.97|-00.56"}
        assert missing and all({s, t} & moved for s, t, _ in missing)
    overall = Agreement(*total)
    assert overall.precision == 1.0 and overall.recall >= 0.99


@pytest.mark.slow
@needs_raw
def test_other_readings_agree_worse(records):
    subset = [records[n] for n in ("FloorPlan1", "FloorPlan5", "FloorPlan13")]

    def f1(rules):
        a = [measure_agreement(r, rules) for r in subset]
        p = sum(x.n_common for x in a) / sum(x.n_predicted for x in a)
        r = sum(x.n_common for x in a) / sum(x.n_shipped for x in a)
        return 2 * p * r / (p + r)

    best = f1(DEFAULT_RULES)
    assert best == 1.0
    for alt in (dict(dy_mode="gap"), dict(item_types=None), dict(point="position"),
                dict(footprint_tol=0.02), dict(dy_support=0.1)):
        assert f1(replace(DEFAULT_RULES, **alt)) < best, alt


@needs_raw
def test_recorded_v_is_eq_13_14_of_the_recorded_distance(records):
    """``properties.distance`` is from the object's first-seen pose; there eq. 13–14 with the
    recording's parameters gives the recorded v (the README's σ/c_base only fit FloorPlan13–15)."""
    for name, rec in records.items():
        nodes = {n["object_id"]: n for n in rec["nodes"]}
        first: dict[str, float] = {}
        for entries in rec["viewpoint_to_objects"].values():
            for e in entries:
                for oid, v in e.items():
                    first.setdefault(oid, v)
        meta = [node["properties"] for node in (nodes[o] for o in first)]
        d = np.array([m["distance"] for m in meta])
        s = np.array([s_max_of(m) for m in meta])
        v = np.array(list(first.values()))
        err = np.abs(soft_visibility(d, s, **recorded_visibility_params(name)) - v)
        assert err.max() < 1e-9, name
        readme_err = np.abs(soft_visibility(d, s, **THESIS_VISIBILITY) - v).max()
        assert (readme_err < 1e-9) == (int(name.removeprefix("FloorPlan")) >= 13), name


@needs_raw
@pytest.mark.parametrize("name", ["FloorPlan1", "FloorPlan4", "FloorPlan10"])
def test_distance_is_from_agent_position_to_object_position(records, name):
    """AI2-THOR's ``distance``: from the agent's position (capsule centre, ~0.901 m above the
    floor, not the camera) to the object's position — not to its AABB nor from the camera."""
    rec, params = records[name], recorded_visibility_params(name)
    nodes = {n["object_id"]: n for n in rec["nodes"]}
    rows = []
    for key, entries in rec["viewpoint_to_objects"].items():
        x, z = ast.literal_eval(re.match(r"^(\{.*\})_", key).group(1)).values()
        for e in entries:
            for oid, v in e.items():
                if 1e-4 < v < 0.9999:  # the inverse is exact away from saturation
                    n = nodes[oid]
                    box = n["properties"]["axisAlignedBoundingBox"]
                    rows.append([x, z, v, s_max_of(n["properties"]), *n["position"],
                                 *box["center"].values(), *box["size"].values()])
    a = np.array(rows)
    d = soft_visibility_distance(a[:, 2], a[:, 3], **params)
    agent = np.stack([a[:, 0], np.full(len(a), 0.901), a[:, 1]], axis=1)
    assert np.abs(np.linalg.norm(agent - a[:, 4:7], axis=1) - d).max() < 1e-3
    camera = agent + [0.0, 0.675, 0.0]  # the standing camera
    lo, hi = a[:, 7:10] - a[:, 10:13] / 2, a[:, 7:10] + a[:, 10:13] / 2
    nearest = np.linalg.norm(camera - np.clip(camera, lo, hi), axis=1)
    assert np.median(np.abs(nearest - d)) > 0.05
    assert np.median(np.abs(np.linalg.norm(camera - a[:, 7:10], axis=1) - d)) > 0.05
