"""Ground-truth relations and soft visibility from AI2-THOR object metadata (no Unity needed).

The functions take AI2-THOR-style object dicts, as found in ``event.metadata["objects"]``:
``objectId``, ``objectType``, ``position`` ``{x, y, z}``, ``axisAlignedBoundingBox`` with
``center`` and ``size`` ``{x, y, z}`` (metres), ``parentReceptacles`` (list of objectIds or None),
``salientMaterials`` and ``visible``. Ids are returned with commas replaced by dots (the recording
machine's locale wrote ``+00,00``), matching the node ids of the shipped scenes.

Relations are computed among the objects visible in one frame (:func:`extract_relations`) and
unioned over all poses of a scene (:func:`union_relations`), following the data set's README
("How the relations were extracted"). Where the README is ambiguous, :class:`Rules` holds the
reading that reproduces the shipped ground truth best (see :func:`measure_agreement` and
``python -m sb3_essgg.scenes.pipeline.relations --src DIR``, which prints the per-scene agreement).
"""

from __future__ import annotations

import argparse
import gzip
import json
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from sb3_essgg.scenes.visibility import THESIS, TRAIN_RECORDING, recorded_params
from sb3_essgg.scripts import run_command

WALL_ID = "Wall"
Relation = tuple[str, str, str]  # (source id, target id, relation name)

#: Objects that can support others (README's group A).
SUPPORT_TYPES = frozenset({
    "Floor", "Wall", "CounterTop", "Cabinet", "Drawer", "Fridge", "Sink", "Shelf", "SideTable",
    "DiningTable", "Chair", "ShelvingUnit", "StoveBurner", "Stool",
})
#: Objects that can be supported. The README says "item B" without a list; these are the types
#: the thesis's own extractor (kueblero's public repository) lists. Reading "any non-support type"
#: instead adds 176 support/placement edges the ground truth lacks (StoveKnob, SinkBasin, Faucet,
#: Pot, Ladle, Microwave, …): precision 0.91 instead of 1.00 over the 13 kitchens.
ITEM_TYPES = frozenset({
    "Apple", "Banana", "Bread", "Potato", "Tomato", "Lettuce", "Knife", "Fork", "Spoon", "Pan",
    "Plate", "Cup", "Mug", "Bowl", "DishSponge", "SoapBottle", "Spatula", "WineBottle",
    "CoffeeMachine", "Toaster", "CreditCard", "CellPhone", "Kettle", "Book", "Pencil", "Pen",
    "AluminumFoil", "Vase", "Statue", "SaltShaker", "PepperShaker", "ButterKnife", "Egg",
    "PaperTowelRoll", "SprayBottle", "Mirror", "Bottle",
})
#: Object type → relation to the pseudo-node Wall (inverse: ``supports_<relation>``).
HANGING = {
    "Mirror": "hanging_on", "Painting": "hanging_on", "Picture": "pasting_on",
    "Poster": "pasting_on", "Window": "embed_on", "LightSwitch": "fixed_on",
}
CONNECTABLE = frozenset({"Cabinet", "Shelf", "Drawer", "SideTable", "ShelvingUnit"})
#: attach_on / has_attachment: attachment type → main types (LightSwitch is attached to Wall).
ATTACHMENTS = {
    "Faucet": ("Sink",), "StoveKnob": ("StoveBurner",), "Button": ("CoffeeMachine",),
    "LightSwitch": (WALL_ID,),
}
#: part_of / has_part: component type → whole types.
COMPONENTS = {
    "Drawer": ("CounterTop", "Cabinet", "SideTable", "Desk"), "StoveKnob": ("StoveBurner",),
    "Knob": ("StoveBurner",),
}

#: Eq. 13–14 parameters the shipped recordings used (:mod:`sb3_essgg.scenes.visibility`): the
#: README's values (σ 1.0, c_base 3.5) fit FloorPlan13–15 exactly, FloorPlan1–12 were recorded
#: with σ 1.5, c_base 2.9 (fit to 1e-14).
THESIS_VISIBILITY = {"sigma": THESIS.sigma, "c_base": THESIS.c_base}
TRAIN_RECORDING_VISIBILITY = {"sigma": TRAIN_RECORDING.sigma, "c_base": TRAIN_RECORDING.c_base}


def recorded_visibility_params(scene_name: str) -> dict[str, float]:
    """The eq. 13–14 ``sigma``/``c_base`` the shipped recording of ``scene_name`` used."""
    params = recorded_params(scene_name)
    return {"sigma": params.sigma, "c_base": params.c_base}


def soft_visibility(distance: float | np.ndarray, s_max: float | np.ndarray, sigma: float = 1.0,
                    c_base: float = 3.5, k_size: float = 1.5, s_ref: float = 0.5
                    ) -> float | np.ndarray:
    """Thesis eq. 13–14: ``v = 1 / (1 + exp(σ (d − c)))``, ``c = c_base + k_size (s_max − s_ref)``.

    Args:
        distance: AI2-THOR's ``distance`` to the object (m); arrays broadcast with ``s_max``.
        s_max: the largest side of the object's axis-aligned bounding box (m).
        sigma: steepness (1/m); c_base, s_ref: metres; k_size: dimensionless.

    Returns:
        v in [0, 1], a float for scalar inputs. Larger objects stay visible farther away.
    """
    c = c_base + k_size * (np.asarray(s_max, dtype=np.float64) - s_ref)
    with np.errstate(over="ignore"):  # exp overflow → v = 0, which is the right limit
        v = 1.0 / (1.0 + np.exp(sigma * (np.asarray(distance, dtype=np.float64) - c)))
    return float(v) if np.ndim(v) == 0 else v


def soft_visibility_distance(v: float | np.ndarray, s_max: float | np.ndarray, sigma: float = 1.0,
                             c_base: float = 3.5, k_size: float = 1.5, s_ref: float = 0.5
                             ) -> float | np.ndarray:
    """Inverse of :func:`soft_visibility`: the distance (m) that gives ``v`` (0 < v < 1)."""
    c = c_base + k_size * (np.asarray(s_max, dtype=np.float64) - s_ref)
    v = np.asarray(v, dtype=np.float64)
    d = c + np.log(1.0 / v - 1.0) / sigma
    return float(d) if np.ndim(d) == 0 else d


def s_max_of(obj: dict) -> float:
    """Largest side (m) of an object's axis-aligned bounding box."""
    return float(max(obj["axisAlignedBoundingBox"]["size"].values()))


@dataclass(frozen=True)
class Rules:
    """Thresholds (metres) and readings of the README's relation rules.

    The defaults are the reading that agrees best with the shipped edges; the alternatives are
    kept so that :func:`measure_agreement` can compare them.
    """

    #: "center": Δy = centre_y(item) − centre_y(support) (README's "Δcentre_y");
    #: "gap": item bottom − support top.
    dy_mode: Literal["center", "gap"] = "center"
    dy_min: float = -0.03
    dy_support: float = 0.05  # supported_by / supports
    dy_placement: float = 0.3  # has_on_top + on / sitting_on / …
    footprint_tol: float = 0.0  # how far the item's xz footprint may stick out of the support's
    #: types that can be supported; None: every type that is not in SUPPORT_TYPES
    item_types: frozenset[str] | None = field(default=ITEM_TYPES)
    #: "aabb": distances between AABB centres; "position": between object positions
    point: Literal["aabb", "position"] = "aabb"
    close_by: float = 0.5
    above_xz: float = 0.1
    above_gap: float = 0.05
    connect: float = 0.2
    attach: float = 0.15
    part: float = 0.3
    first_match_only: bool = True  # attach/part: only the first match (frame order) per type
    wall_attachment: bool = True  # LightSwitch attach_on Wall (as the recording has it)


DEFAULT_RULES = Rules()


def _normalise_id(object_id: str) -> str:
    return object_id.replace(",", ".")


def placement_relation(item: dict, support_type: str) -> str:
    """Subtype of the item→support placement relation (README: standing/lying/sitting/on)."""
    materials = set(item.get("salientMaterials") or ())
    kind = item["objectType"]
    if (kind in {"Statue", "Vase"} and support_type in {"Desk", "Shelf", "CounterTop", "Cabinet"}
            and materials & {"Metal", "Ceramic"}):
        return "standing_on"
    if (kind in {"Pillow", "TeddyBear"} and support_type in {"Sofa", "Bed"}
            and materials & {"Sponge", "Fabric"}):
        return "lying_on"
    if kind in {"Mug", "Cup", "Pan", "Bottle"}:
        return "sitting_on"
    return "on"


@dataclass(frozen=True)
class _FrameGeometry:
    """The K visible objects of one frame as arrays (metres, AI2-THOR world axes)."""

    objs: list[dict]
    ids: list[str]  # normalised ids (dots)
    types: list[str]
    centre: np.ndarray  # (K,3) AABB centres
    lo: np.ndarray  # (K,3) AABB minima
    hi: np.ndarray  # (K,3) AABB maxima
    point: np.ndarray  # (K,3) the points distances are measured between (see Rules.point)
    dist: np.ndarray  # (K,K) distance between points
    dist_xz: np.ndarray  # (K,K) horizontal (x-z) distance between points

    @classmethod
    def of(cls, objs: list[dict], rules: Rules) -> _FrameGeometry:
        box = [o["axisAlignedBoundingBox"] for o in objs]
        centre = np.array([[b["center"][a] for a in "xyz"] for b in box], dtype=np.float64)
        size = np.array([[b["size"][a] for a in "xyz"] for b in box], dtype=np.float64)
        point = centre if rules.point == "aabb" else np.array(
            [[o["position"][a] for a in "xyz"] for o in objs], dtype=np.float64)
        diff = point[:, None, :] - point[None, :, :]
        return cls(objs, [_normalise_id(o["objectId"]) for o in objs],
                   [o["objectType"] for o in objs], centre, centre - size / 2, centre + size / 2,
                   point, np.linalg.norm(diff, axis=-1), np.linalg.norm(diff[..., [0, 2]], axis=-1))


class _RelationSet:
    """Ordered set of relation triples between the objects of one frame (by index) or Wall."""

    def __init__(self, ids: list[str]) -> None:
        self.ids = ids
        self.out: dict[Relation, None] = {}

    def add(self, i: int, j: int | str, rel: str) -> None:
        self.out[(self.ids[i], self.ids[j] if isinstance(j, int) else j, rel)] = None

    def add_pair(self, i: int, j: int, rel: str, inverse: str) -> None:
        self.add(i, j, rel)
        self.add(j, i, inverse)

    def add_wall_pair(self, i: int, rel: str, inverse: str) -> None:
        """``i --rel--> Wall`` and ``Wall --inverse--> i``."""
        self.add(i, WALL_ID, rel)
        self.out[(WALL_ID, self.ids[i], inverse)] = None


def _support_relations(g: _FrameGeometry, rules: Rules, rs: _RelationSet) -> None:
    """supported_by / supports and the placement relations / has_on_top: item i on support j
    when i's xz footprint lies within j's (± tolerance) and i is a little above j."""
    t = rules.footprint_tol
    lo, hi, centre = g.lo, g.hi, g.centre
    inside = np.all((lo[:, None, [0, 2]] >= lo[None, :, [0, 2]] - t)
                    & (hi[:, None, [0, 2]] <= hi[None, :, [0, 2]] + t), axis=-1)
    if rules.dy_mode == "center":
        dy = centre[:, None, 1] - centre[None, :, 1]
    else:
        dy = lo[:, None, 1] - hi[None, :, 1]
    is_support = np.array([x in SUPPORT_TYPES for x in g.types])
    is_item = np.array([(x in rules.item_types) if rules.item_types is not None
                        else x not in SUPPORT_TYPES for x in g.types])
    other = ~np.eye(len(g.types), dtype=bool)
    candidate = is_item[:, None] & is_support[None, :] & other & inside & (dy > rules.dy_min)
    for i, j in zip(*np.nonzero(candidate & (dy < rules.dy_support)), strict=True):
        rs.add_pair(int(i), int(j), "supported_by", "supports")
    for j, i in zip(*np.nonzero((candidate & (dy < rules.dy_placement)).T), strict=True):
        rs.add_pair(int(i), int(j), placement_relation(g.objs[i], g.types[j]), "has_on_top")


def _receptacle_relations(g: _FrameGeometry, rules: Rules, rs: _RelationSet) -> None:
    """close_by and above / below between objects with the same first parent receptacle."""
    groups: dict[str, list[int]] = {}  # by first parent, in first-appearance order
    for i, o in enumerate(g.objs):
        if o.get("parentReceptacles"):
            groups.setdefault(o["parentReceptacles"][0], []).append(i)
    for group in groups.values():
        for a, i in enumerate(group):
            for j in group[a + 1:]:
                if g.dist[i, j] < rules.close_by:
                    rs.add_pair(i, j, "close_by", "close_by")
                if g.dist_xz[i, j] < rules.above_xz:
                    if g.point[i, 1] > g.point[j, 1] + rules.above_gap:
                        rs.add_pair(i, j, "above", "below")
                    elif g.point[j, 1] > g.point[i, 1] + rules.above_gap:
                        rs.add_pair(j, i, "above", "below")


def _attachment_relations(g: _FrameGeometry, rules: Rules, rs: _RelationSet) -> None:
    """attach_on / has_attachment, part_of / has_part: per whole type, the first object (frame
    order, not the nearest) within the radius — as the recording did."""
    types = g.types
    for table, radius, rel, inverse in ((ATTACHMENTS, rules.attach, "attach_on", "has_attachment"),
                                        (COMPONENTS, rules.part, "part_of", "has_part")):
        for i, kind in enumerate(types):
            for whole in table.get(kind, ()):
                if whole == WALL_ID:
                    if rules.wall_attachment:
                        rs.add_wall_pair(i, rel, inverse)
                    continue
                for j in range(len(types)):
                    if j != i and types[j] == whole and g.dist[i, j] < radius:
                        rs.add_pair(i, j, rel, inverse)
                        if rules.first_match_only:
                            break


def extract_relations(objects: Sequence[dict], rules: Rules = DEFAULT_RULES) -> list[Relation]:
    """Relations among the visible objects of one frame (those without ``visible`` count too).

    Returns ``(source id, target id, relation)`` triples without duplicates, in a fixed rule
    order; relations to the pseudo-node ``"Wall"`` are included (the converter drops them).
    """
    objs = [o for o in objects if o.get("visible", True)]
    if not objs:
        return []
    g = _FrameGeometry.of(objs, rules)
    rs = _RelationSet(g.ids)
    _support_relations(g, rules, rs)
    # Hanging on the pseudo-node Wall (AI2-THOR has no wall objects, so it is always assumed).
    for i, kind in enumerate(g.types):
        if kind in HANGING:
            rs.add_wall_pair(i, HANGING[kind], f"supports_{HANGING[kind]}")
    _receptacle_relations(g, rules, rs)
    # connects_to: neighbouring furniture pieces of the same type.
    k = len(objs)
    for i in range(k):
        for j in range(i + 1, k):
            if (g.types[i] in CONNECTABLE and g.types[i] == g.types[j]
                    and g.dist[i, j] < rules.connect):
                rs.add_pair(i, j, "connects_to", "connects_to")
    _attachment_relations(g, rules, rs)
    return list(rs.out)


def union_relations(frames: Iterable[Sequence[dict]], rules: Rules = DEFAULT_RULES
                    ) -> list[Relation]:
    """Union of :func:`extract_relations` over frames (e.g. all poses), in first-seen order."""
    out: dict[Relation, None] = {}
    for objects in frames:
        out.update(dict.fromkeys(extract_relations(objects, rules)))
    return list(out)


# -- reproducing the shipped ground truth from the raw recordings ---------------------------------

def node_metadata(node: dict) -> dict:
    """An AI2-THOR-style object dict from a raw scene node (its recorded ``properties``)."""
    x, y, z = node["position"]
    return {**node["properties"], "objectId": node["object_id"], "objectType": node["name"],
            "position": {"x": x, "y": y, "z": z}, "visible": True}


def record_frames(record: dict) -> Iterator[list[dict]]:
    """Per recorded pose, the metadata of the objects recorded visible there (recorded order)."""
    meta = {n["object_id"]: node_metadata(n) for n in record["nodes"]}
    for entries in record["viewpoint_to_objects"].values():
        yield [meta[oid] for entry in entries for oid in entry]


@dataclass(frozen=True)
class Agreement:
    """Edge agreement of re-extracted relations with the shipped ones (incl. Wall edges)."""

    n_predicted: int
    n_shipped: int
    n_common: int

    @property
    def precision(self) -> float:
        return self.n_common / self.n_predicted if self.n_predicted else 1.0

    @property
    def recall(self) -> float:
        return self.n_common / self.n_shipped if self.n_shipped else 1.0


def measure_agreement(record: dict, rules: Rules = DEFAULT_RULES) -> Agreement:
    """Re-run the extractor over a raw recording's poses and compare with its shipped edges."""
    predicted = set(union_relations(record_frames(record), rules))
    shipped = {(e["source"], e["target"], e["relation"]) for e in record["edges"]}
    return Agreement(len(predicted), len(shipped), len(predicted & shipped))


def load_record(path: str | Path) -> dict:
    """Decode one raw ``FloorPlanN.json.gz`` recording."""
    with gzip.open(path, "rt") as fh:
        return json.load(fh)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Agreement of re-extracted relations with the "
                                     "shipped ground truth, per raw FloorPlanN.json.gz")
    parser.add_argument("--src", required=True, help="folder with the raw FloorPlanN.json.gz")
    args = parser.parse_args(argv)
    files = sorted(Path(args.src).glob("FloorPlan*.json.gz"),
                   key=lambda p: int(p.name.split(".")[0].removeprefix("FloorPlan")))
    total = [0, 0, 0]
    print(f"{'scene':12s} {'pred':>5s} {'gt':>5s} {'common':>6s} {'precision':>9s} {'recall':>6s}")
    for f in files:
        a = measure_agreement(load_record(f))
        total = [total[0] + a.n_predicted, total[1] + a.n_shipped, total[2] + a.n_common]
        print(f"{f.name.split('.')[0]:12s} {a.n_predicted:5d} {a.n_shipped:5d} {a.n_common:6d} "
              f"{a.precision:9.3f} {a.recall:6.3f}")
    a = Agreement(*total)
    print(f"{'overall':12s} {a.n_predicted:5d} {a.n_shipped:5d} {a.n_common:6d} "
          f"{a.precision:9.3f} {a.recall:6.3f}")


if __name__ == "__main__":
    run_command(main)
