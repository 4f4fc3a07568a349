"""Tests of youbotsim.blueprint: the format, the loader and every validation rule."""

from __future__ import annotations

import copy
import math
import runpy
from pathlib import Path
from typing import Any, Callable

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import blueprint_file
from youbotsim.blueprint import (
    TOLERANCE,
    Blueprint,
    Part,
    PartType,
    Pose,
    box_penetration,
    candidate_pairs,
    find_cycle,
    load_blueprint,
    parse_blueprint,
    part_box,
    support_relations,
    topological_order,
    validate_blueprint,
)
from youbotsim.errors import BlueprintError

HALF_PI = math.pi / 2


# ------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------


def base() -> dict[str, Any]:
    """A small valid blueprint: a beam on the ground, two stacked cubes, a loose cube."""
    return {
        "name": "mini",
        "part_types": {
            "beam": {"model": "beam.xml", "size": [0.32, 0.07, 0.04], "tau": 30.0, "supply": 1,
                     "grip_width": 0.024},
            "cube": {"model": "cube_blue.xml", "size": [0.04, 0.04, 0.04], "tau": 20.0, "supply": 3,
                     "grip_width": 0.04},
        },
        "parts": [
            {"id": "beam0", "type": "beam", "position": [0.0, 0.0, 0.02], "yaw": 0.0},
            {"id": "c0", "type": "cube", "position": [0.5, 0.0, 0.02]},
            {"id": "c1", "type": "cube", "position": [0.5, 0.0, 0.06], "depends_on": ["c0"]},
            {"id": "c2", "type": "cube", "position": [-0.5, 0.0, 0.02]},
        ],
    }


def parse(data: dict[str, Any]) -> Blueprint:
    return parse_blueprint(yaml.safe_dump(data, sort_keys=False), source="mini.yaml")


def error_of(data: dict[str, Any] | str) -> BlueprintError:
    text = data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False)
    with pytest.raises(BlueprintError) as info:
        parse_blueprint(text, source="mini.yaml")
    err = info.value
    assert err.file == "mini.yaml"
    assert "\n" not in str(err)
    return err


def part(data: dict[str, Any], pid: str) -> dict[str, Any]:
    return next(p for p in data["parts"] if p["id"] == pid)


def mutated(fn: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    data = copy.deepcopy(base())
    fn(data)
    return data


# ------------------------------------------------------------------------------------------
# shipped blueprints
# ------------------------------------------------------------------------------------------


def test_base_is_valid() -> None:
    bp = parse(base())
    assert bp.name == "mini" and len(bp) == 4
    assert bp.part("c1").depends_on == ("c0",)
    assert bp.type_counts() == {"beam": 1, "cube": 3}
    rests_on, on_ground = support_relations(bp)
    assert rests_on == {"c1": ["c0"]}
    assert on_ground == {"beam0", "c0", "c2"}


@pytest.mark.parametrize("name", ["square", "tower"])
def test_log_cabins_follow_the_agreed_geometry(name: str) -> None:
    bp = load_blueprint(blueprint_file(name))
    layers = {"square": 2, "tower": 6}[name]
    assert len(bp) == 2 * layers
    beam = bp.part_types["beam"]
    assert beam.size == (0.32, 0.07, 0.04) and beam.grip_width == 0.024 and beam.tau == 30.0
    assert beam.supply >= len(bp)  # the tower keeps two spare beams in the cache
    assert bp.gr_edges() == []
    for k in range(layers):
        layer = [p for p in bp if math.isclose(p.pose.position[2], 0.020 + 0.040 * k)]
        assert len(layer) == 2
        for p in layer:
            x, y, _ = p.pose.position
            if k % 2 == 0:
                assert math.isclose(abs(y), 0.125) and x == 0.0 and math.isclose(p.pose.yaw, 0.0)
            else:
                assert math.isclose(abs(x), 0.125) and y == 0.0 and math.isclose(p.pose.yaw, HALF_PI)
            below = {q.id for q in bp if math.isclose(q.pose.position[2], 0.020 + 0.040 * (k - 1))}
            assert set(p.depends_on) == below
    rests_on, _ = support_relations(bp)
    assert all(len(v) == 2 for v in rests_on.values()) and len(rests_on) == len(bp) - 2


def test_stairs_follow_the_agreed_geometry() -> None:
    # Columns 0.060 m apart (blueprints/README.md, 'Reachability in the stairs'): more than the
    # palm's reach from a cube's centre along x (0.025 m) plus its clearance (0.010 m) plus the
    # neighbour's half width (0.020 m), so no cube is in the way of another one's placement.
    bp = load_blueprint(blueprint_file("stairs"))
    assert bp.type_counts() == {"blue_cube": 3, "red_cube": 3}
    columns: dict[float, list[Part]] = {}
    for p in bp:
        columns.setdefault(p.pose.position[0], []).append(p)
    assert sorted(columns) == [-0.06, 0.0, 0.06]
    for height, x in zip((1, 2, 3), (-0.06, 0.0, 0.06)):
        col = sorted(columns[x], key=lambda p: p.pose.position[2])
        assert len(col) == height
        for k, p in enumerate(col):
            assert math.isclose(p.pose.position[2], 0.020 + 0.040 * k) and p.pose.position[1] == 0.0
            assert p.type == ("red_cube" if k == height - 1 else "blue_cube")
            assert p.depends_on == ((col[k - 1].id,) if k else ())
    # The gap between columns exceeds what the palm rule needs, so G_r is empty: no edge at all,
    # in particular none from a red cube to a blue one (with the reds out every blue stays
    # placeable).
    from youbotsim.generate.reach import PALM_CLEARANCE, default_reach_model

    gap = 0.06 - 0.04
    assert gap > default_reach_model().palm_half[0] - 0.02 + PALM_CLEARANCE
    assert bp.gr_edges() == []


def test_airplane_meets_the_brief() -> None:
    bp = load_blueprint(blueprint_file("airplane"))
    assert len(bp) >= 150
    counts = bp.type_counts()
    assert counts["fuselage_panel"] == 32
    for prefix in ("fuselage_", "wing_", "tail_", "cabin_"):
        assert any(t.startswith(prefix) and n for t, n in counts.items()), prefix
    frame = {"fuselage_post", "fuselage_rib", "fuselage_stringer"}
    order = topological_order(bp, "p")
    pos = {pid: i for i, pid in enumerate(order)}
    for p in bp:
        if p.type == "fuselage_panel":
            assert p.depends_on and all(bp.type_of(u).name in frame for u in p.depends_on)
            assert p.reach_first and all(bp.type_of(u).name == "cabin_seat" for u in p.reach_first)
            assert all(pos[u] < pos[p.id] for u in p.depends_on)
    # every seat is closed over by exactly one side panel and one roof panel
    closers: dict[str, list[str]] = {}
    for u, v in bp.gr_edges():
        closers.setdefault(u, []).append(v)
    seats = [p.id for p in bp if p.type == "cabin_seat"]
    assert seats and all(len(closers[s]) == 2 for s in seats)
    for t in bp.part_types.values():
        assert t.supply == counts[t.name]


def test_airplane_generator_is_deterministic_and_committed(blueprints_dir: Path) -> None:
    mod = runpy.run_path(str(blueprints_dir / "make_airplane.py"), run_name="make_airplane")
    first = mod["render"](mod["build"]())
    assert first == mod["render"](mod["build"]())
    assert first == blueprint_file("airplane").read_text()
    assert mod["main"](["--check"]) == 0


# ------------------------------------------------------------------------------------------
# YAML and key errors
# ------------------------------------------------------------------------------------------


def test_yaml_syntax_error_names_the_line() -> None:
    text = "name: x\npart_types:\n  beam: {model: beam.xml\nparts: []\n"
    err = error_of(text)
    assert "YAML syntax error at line" in err.message
    text = "name: x\nparts:\n  - id: a\n   type: b\n"
    err = error_of(text)
    assert "line 4" in err.message


def test_duplicate_yaml_key() -> None:
    text = yaml.safe_dump(base(), sort_keys=False).replace("name: mini", "name: mini\nname: again")
    err = error_of(text)
    assert err.field == "name" and "duplicate key" in err.message and "line 2" in err.message
    text = yaml.safe_dump(base(), sort_keys=False).replace("  - c0\n", "  - c0\n  depends_on: []\n", 1)
    err = error_of(text)
    assert (err.part, err.field) == ("c1", "depends_on") and "duplicate key" in err.message


@pytest.mark.parametrize(
    "where, wrong, right",
    [
        ("top", "part_type", "part_types"),
        ("type", "gripwidth", "grip_width"),
        ("part", "depends_onn", "depends_on"),
        ("part", "reachfirst", "reach_first"),
        ("part", "postion", "position"),
    ],
)
def test_misspelt_key_suggests_the_valid_one(where: str, wrong: str, right: str) -> None:
    def fn(d: dict[str, Any]) -> None:
        target = {"top": d, "type": d["part_types"]["cube"], "part": part(d, "c1")}[where]
        if right in target:
            target[wrong] = target.pop(right)
        else:
            target[wrong] = []

    err = error_of(mutated(fn))
    assert err.field == wrong
    assert f"did you mean {right!r}" in err.message
    if where == "part":
        assert err.part == "c1" and "line" in err.message


def test_unknown_key_without_close_match_lists_valid_keys() -> None:
    err = error_of(mutated(lambda d: part(d, "c0").update(colour="red")))
    assert err.part == "c0" and err.field == "colour" and "valid keys" in err.message


@pytest.mark.parametrize(
    "fn, part_id, fld",
    [
        (lambda d: d.pop("parts"), None, "parts"),
        (lambda d: d.pop("name"), None, "name"),
        (lambda d: d["part_types"]["cube"].pop("tau"), "cube", "tau"),
        (lambda d: d["part_types"]["beam"].pop("grip_width"), "beam", "grip_width"),
        (lambda d: part(d, "c1").pop("position"), "c1", "position"),
        (lambda d: part(d, "c1").pop("type"), "c1", "type"),
        (lambda d: d["parts"][2].pop("id"), "#2", "id"),
    ],
)
def test_missing_key(fn: Callable[[dict[str, Any]], None], part_id: str | None, fld: str) -> None:
    err = error_of(mutated(fn))
    assert (err.part, err.field) == (part_id, fld)
    assert "missing key" in err.message


@pytest.mark.parametrize(
    "text, needle",
    [
        ("", "is empty"),
        ("# only a comment\n", "is empty"),
        ("- a\n- b\n", "top level must be a mapping"),
        ("just text\n", "top level must be a mapping"),
        ("name: x\npart_types: {}\nparts: []\n", "non-empty mapping"),
    ],
)
def test_wrong_document_shape(text: str, needle: str) -> None:
    assert needle in error_of(text).message


def test_parts_must_be_mappings_and_lists() -> None:
    err = error_of(mutated(lambda d: d["parts"].append("c9")))
    assert err.part == "#4" and "must be a mapping" in err.message
    err = error_of(mutated(lambda d: part(d, "c1").update(depends_on="c0")))
    assert (err.part, err.field) == ("c1", "depends_on") and "list of part ids" in err.message


# ------------------------------------------------------------------------------------------
# references and values
# ------------------------------------------------------------------------------------------


def test_duplicate_id() -> None:
    err = error_of(mutated(lambda d: part(d, "c2").update(id="c0")))
    assert (err.part, err.field) == ("c0", "id") and "duplicate id" in err.message


def test_dangling_reference() -> None:
    err = error_of(mutated(lambda d: part(d, "c1").update(depends_on=["c0", "c00"])))
    assert (err.part, err.field) == ("c1", "depends_on") and "unknown part 'c00'" in err.message
    err = error_of(mutated(lambda d: part(d, "c2").update(reach_first=["nope"])))
    assert (err.part, err.field) == ("c2", "reach_first") and "'nope'" in err.message


def test_unknown_part_type_suggests() -> None:
    err = error_of(mutated(lambda d: part(d, "c2").update(type="cubes")))
    assert (err.part, err.field) == ("c2", "type") and "did you mean 'cube'" in err.message


def test_listing_a_part_twice_or_itself() -> None:
    err = error_of(mutated(lambda d: part(d, "c1").update(depends_on=["c0", "c0"])))
    assert "twice" in err.message
    err = error_of(mutated(lambda d: part(d, "c2").update(reach_first=["c2"])))
    assert (err.part, err.field) == ("c2", "reach_first") and "c2 -> c2" in err.message


def _set_type(name: str, key: str, value: Any) -> Callable[[dict[str, Any]], None]:
    return lambda d: d["part_types"][name].__setitem__(key, value)


def _set_part(pid: str, key: str, value: Any) -> Callable[[dict[str, Any]], None]:
    return lambda d: part(d, pid).__setitem__(key, value)


@pytest.mark.parametrize(
    "fn, part_id, fld, needle",
    [
        (_set_part("c2", "position", [float("nan"), 0.0, 0.02]), "c2", "position", "finite"),
        (_set_part("c2", "position", [0.0, float("inf"), 0.02]), "c2", "position", "finite"),
        (_set_part("c2", "position", [150.0, 0.0, 0.02]), "c2", "position", "100 m"),
        (_set_part("c2", "position", [0.0, 0.02]), "c2", "position", "3 numbers"),
        (_set_part("c2", "position", [0.0, "0", 0.02]), "c2", "position", "number"),
        (_set_part("c2", "position", [0.0, True, 0.02]), "c2", "position", "number"),
        (_set_part("c2", "yaw", float("nan")), "c2", "yaw", "finite"),
        (_set_part("c2", "yaw", 100.0), "c2", "yaw", "2π"),
        (_set_part("c2", "quaternion", [0.0, 0.0, 0.0, 0.0]), "c2", "quaternion", "normalised"),
        (_set_part("c2", "quaternion", [2.0, 0.0, 0.0, 0.0]), "c2", "quaternion", "unit"),
        (_set_part("c2", "quaternion", [1.0, 0.0, 0.0]), "c2", "quaternion", "4 numbers"),
        (_set_part("beam0", "quaternion", [1.0, 0.0, 0.0, 0.0]), "beam0", "quaternion", "not both"),
        (_set_type("cube", "size", [0.04, -0.04, 0.04]), "cube", "size", "between"),
        (_set_type("cube", "size", [0.04, 0.0, 0.04]), "cube", "size", "between"),
        (_set_type("cube", "size", [0.04, 0.04, 50.0]), "cube", "size", "between"),
        (_set_type("cube", "size", [0.04, 0.04, float("inf")]), "cube", "size", "finite"),
        (_set_type("cube", "tau", 0.0), "cube", "tau", "> 0"),
        (_set_type("cube", "tau", -3.0), "cube", "tau", "> 0"),
        (_set_type("cube", "tau", float("nan")), "cube", "tau", "finite"),
        (_set_type("cube", "tau", 1e9), "cube", "tau", "<="),
        (_set_type("cube", "supply", -1), "cube", "supply", "between 0"),
        (_set_type("cube", "supply", 1.5), "cube", "supply", "whole number"),
        (_set_type("cube", "supply", "3"), "cube", "supply", "whole number"),
        (_set_type("cube", "supply", True), "cube", "supply", "whole number"),
        (_set_type("cube", "grip_width", 0.0), "cube", "grip_width", "> 0"),
        (_set_type("cube", "grip_width", 0.5), "cube", "grip_width", "no larger"),
        (_set_type("cube", "model", "/abs/cube.xml"), "cube", "model", ".xml"),
        (_set_type("cube", "model", "cube.stl"), "cube", "model", ".xml"),
        (_set_type("cube", "model", 3), "cube", "model", "file name"),
        (lambda d: d.update(name=""), None, "name", "non-empty"),
    ],
)
def test_bad_values(fn: Callable[[dict[str, Any]], None], part_id: str | None, fld: str, needle: str) -> None:
    err = error_of(mutated(fn))
    assert (err.part, err.field) == (part_id, fld)
    assert needle in err.message


@pytest.mark.parametrize("text, value", [("2e1", 20.0), ("2.0e1", 20.0), ("2.0E+1", 20.0), ("200e-1", 20.0),
                                         (".2e2", 20.0)])
def test_numbers_with_an_exponent_are_numbers(text: str, value: float) -> None:
    # YAML 1.2's floats: PyYAML alone reads 2e1 and 2.0e1 as text (its exponent needs a sign)
    bp = parse_blueprint(yaml.safe_dump(base(), sort_keys=False).replace("tau: 20.0", f"tau: {text}"), "mini.yaml")
    assert bp.part_types["cube"].tau == value


def test_a_quoted_number_is_refused_with_a_hint() -> None:
    text = yaml.safe_dump(base(), sort_keys=False).replace("tau: 20.0", "tau: '20'")
    err = error_of(text)
    assert err.field == "tau" and "without the quotes" in err.message
    err = error_of(yaml.safe_dump(base(), sort_keys=False).replace("tau: 20.0", "tau: twenty"))
    assert err.field == "tau" and "quotes" not in err.message


def test_merge_keys_are_overridden_by_the_mapping_s_own_keys() -> None:
    text = """name: m
part_types:
  blue: &cube {model: cube_blue.xml, size: [0.04, 0.04, 0.04], tau: 20.0, supply: 2, grip_width: 0.04}
  more:
    <<: *cube
    supply: 3
parts:
  - &a {id: a, type: blue, position: [0.5, 0.0, 0.02]}
  - {<<: *a, id: b, type: more, position: [0.5, 0.3, 0.02]}
"""
    bp = parse_blueprint(text, "m.yaml")
    assert bp.part_types["more"].supply == 3 and bp.part_types["more"].tau == 20.0
    assert bp.part("b").type == "more" and bp.part("b").pose.position[1] == 0.3
    # the mapping's own key given twice is still a duplicate
    err = error_of(text.replace("    supply: 3\n", "    supply: 3\n    supply: 4\n"))
    assert err.field == "supply" and "duplicate key" in err.message and "line 7" in err.message


def test_supply_accepts_whole_floats_and_quaternion_is_normalised() -> None:
    bp = parse(mutated(lambda d: (_set_type("cube", "supply", 3.0)(d),
                                  _set_part("c2", "quaternion", [0.70711, 0.0, 0.0, 0.70711])(d))))
    assert bp.part_types["cube"].supply == 3 and isinstance(bp.part_types["cube"].supply, int)
    q = bp.part("c2").pose.quaternion
    assert math.isclose(sum(c * c for c in q), 1.0, abs_tol=1e-12)
    assert math.isclose(bp.part("c2").pose.yaw, HALF_PI, abs_tol=1e-9)


def test_integer_ids_become_strings() -> None:
    def fn(d: dict[str, Any]) -> None:
        part(d, "c0")["id"] = 7
        part(d, "c1")["depends_on"] = [7]

    bp = parse(mutated(fn))
    assert bp.part("c1").depends_on == ("7",)


# ------------------------------------------------------------------------------------------
# graphs
# ------------------------------------------------------------------------------------------


def test_find_cycle() -> None:
    assert find_cycle(["a", "b", "c"], [("a", "b"), ("b", "c")]) is None
    cyc = find_cycle(["a", "b", "c"], [("a", "b"), ("b", "c"), ("c", "a")])
    assert cyc == ["a", "b", "c", "a"]
    assert find_cycle(["x"], [("x", "x")]) == ["x", "x"]
    # deep chain: iterative, no RecursionError
    n = 5000
    nodes = [f"n{i}" for i in range(n)]
    edges = [(nodes[i], nodes[i + 1]) for i in range(n - 1)]
    assert find_cycle(nodes, edges) is None
    cyc = find_cycle(nodes, edges + [(nodes[-1], nodes[0])])
    assert cyc is not None and len(cyc) == n + 1 and cyc[0] == cyc[-1]


def test_cycle_in_gp_is_printed() -> None:
    def fn(d: dict[str, Any]) -> None:
        part(d, "c0")["depends_on"] = ["c2"]
        part(d, "c2")["depends_on"] = ["c1"]

    err = error_of(mutated(fn))
    assert err.field == "depends_on" and "cycle in G_p" in err.message
    # The named part is the one whose depends_on closes the cycle (c0 lists c2).
    assert err.part == "c0" and "c0 -> c1 -> c2 -> c0 (u -> v means u must be placed before v)" in err.message


def test_cycle_in_gr_is_printed() -> None:
    def fn(d: dict[str, Any]) -> None:
        part(d, "beam0")["reach_first"] = ["c2"]
        part(d, "c2")["reach_first"] = ["beam0"]

    err = error_of(mutated(fn))
    assert err.field == "reach_first" and "cycle in G_r" in err.message
    assert "beam0 -> c2 -> beam0" in err.message or "c2 -> beam0 -> c2" in err.message


def test_cycle_in_the_union_only() -> None:
    # c0 -> c1 in G_p, c1 -> c0 in G_r: each graph alone is acyclic.
    err = error_of(mutated(lambda d: part(d, "c0").update(reach_first=["c1"])))
    assert (err.part, err.field) == ("c0", "reach_first")
    assert "G_p ∪ G_r" in err.message and "c0 -> c1 -> c0" in err.message


def test_topological_order_respects_both_graphs() -> None:
    bp = load_blueprint(blueprint_file("stairs"))
    order = topological_order(bp)
    pos = {pid: i for i, pid in enumerate(order)}
    assert sorted(order) == sorted(bp.ids)
    assert all(pos[u] < pos[v] for u, v in bp.gp_edges() + bp.gr_edges())
    with pytest.raises(ValueError):
        topological_order(bp, "x")


# ------------------------------------------------------------------------------------------
# geometry
# ------------------------------------------------------------------------------------------


def test_overlap_is_refused() -> None:
    err = error_of(mutated(_set_part("c2", "position", [0.5, 0.0, 0.02])))  # on top of c0
    assert (err.part, err.field) == ("c2", "position") and "overlaps part 'c0'" in err.message
    # 2 mm interpenetration of side faces
    err = error_of(mutated(_set_part("c2", "position", [0.5 - 0.038, 0.0, 0.02])))
    assert "overlaps part 'c0' by 2.0 mm" in err.message


@pytest.mark.parametrize("gap", [0.0, -0.0005, 0.003])
def test_touching_within_tolerance_is_fine(gap: float) -> None:
    bp = parse(mutated(_set_part("c2", "position", [0.5 - 0.04 - gap, 0.0, 0.02])))
    rests_on, _ = support_relations(bp)
    assert "c2" not in rests_on  # side by side: neither rests on the other


def test_oriented_boxes_are_exact_for_yaw() -> None:
    # A cube turned 45 degrees next to the beam's corner (0.16, 0.035): its axis-aligned bounds
    # overlap the beam's by 5 mm in x and y, but the rotated box stays clear of the corner.
    s = 0.02 * math.sqrt(2.0)  # half diagonal of the cube's footprint
    cx, cy = 0.16 + s - 0.005, 0.035 + s - 0.005
    bp = parse(mutated(lambda d: part(d, "c2").update(position=[cx, cy, 0.02], yaw=math.pi / 4)))
    boxes = {p.id: part_box(p.pose, bp.part_types[p.type].size) for p in bp}
    assert boxes["c2"].upright
    assert box_penetration(boxes["beam0"], boxes["c2"]) < 0
    # With a corner pushed 8 mm into the beam's end face it overlaps, by exactly 8 mm.
    err = error_of(mutated(lambda d: part(d, "c2").update(position=[0.16 + s - 0.008, 0.0, 0.02],
                                                            yaw=math.pi / 4)))
    assert err.part == "c2" and "overlaps part 'beam0' by 8.0 mm" in err.message


def test_tilted_boxes_use_the_full_separating_axis_test() -> None:
    size = (0.04, 0.04, 0.04)
    h = math.pi / 8  # 45 degrees about x: the y-z cross-section is a diamond
    a = part_box(Pose((0.0, 0.0, 0.1), (math.cos(h), math.sin(h), 0.0, 0.0)), size)
    s = 0.02 * math.sqrt(2.0)
    assert not a.upright
    assert math.isclose(a.extent[1], s) and math.isclose(a.extent[2], s)
    assert math.isclose(a.bottom, 0.1 - s)
    # A cube whose bounds overlap the tilted cube's by 3 mm in y and 4 mm in z, near the
    # diamond's side vertex where the tilted cube is only 3 mm tall: apart.
    b = part_box(Pose((0.0, s + 0.02 - 0.003, 0.1 + 0.02 + 0.0043)), size)
    assert box_penetration(a, b) < 0
    # The same cube 8 mm lower meets the diamond's vertex: they overlap.
    c = part_box(Pose((0.0, s + 0.02 - 0.003, 0.1 + 0.02 - 0.0083)), size)
    assert box_penetration(a, c) > TOLERANCE


def test_undeclared_support_is_refused() -> None:
    err = error_of(mutated(_set_part("c1", "depends_on", [])))
    assert (err.part, err.field) == ("c1", "depends_on")
    assert "rests on part 'c0'" in err.message


def test_support_across_two_parts_needs_both() -> None:
    # a beam lying across two cubes
    def fn(d: dict[str, Any]) -> None:
        d["parts"] = [
            {"id": "a", "type": "cube", "position": [-0.12, 0.0, 0.02]},
            {"id": "b", "type": "cube", "position": [0.12, 0.0, 0.02]},
            {"id": "top", "type": "beam", "position": [0.0, 0.0, 0.06], "depends_on": ["a"]},
        ]

    err = error_of(mutated(fn))
    assert err.part == "top" and "rests on part 'b'" in err.message
    data = mutated(fn)
    part(data, "top")["depends_on"] = ["a", "b"]
    assert support_relations(parse(data))[0] == {"top": ["a", "b"]}


def test_floating_and_edge_contact() -> None:
    err = error_of(mutated(_set_part("c2", "position", [-0.5, 0.0, 0.2])))
    assert (err.part, err.field) == ("c2", "position") and "floats" in err.message
    # resting on c0 only along an edge (zero footprint area) is floating too
    err = error_of(mutated(lambda d: part(d, "c1").update(position=[0.54, 0.0, 0.06])))
    assert err.part == "c1" and "floats" in err.message
    # 2 mm of footprint overlap is support
    bp = parse(mutated(lambda d: part(d, "c1").update(position=[0.538, 0.0, 0.06])))
    assert support_relations(bp)[0] == {"c1": ["c0"]}


def test_below_ground_is_refused() -> None:
    err = error_of(mutated(_set_part("c2", "position", [-0.5, 0.0, 0.015])))
    assert (err.part, err.field) == ("c2", "position") and "below the ground" in err.message
    bp = parse(mutated(_set_part("c2", "position", [-0.5, 0.0, 0.0205])))  # 0.5 mm up: on ground
    assert "c2" in support_relations(bp)[1]


def test_panel_on_edge_by_quaternion_is_upright_and_exact() -> None:
    bp = load_blueprint(blueprint_file("airplane"))
    side = bp.part("fus_side_0r")
    box = part_box(side.pose, bp.type_of(side.id).size)
    assert box.upright
    assert [round(e * 2, 9) for e in box.extent] == [0.45, 0.02, 0.5]
    assert math.isclose(box.bottom, 0.0, abs_tol=1e-12)


def test_validate_blueprint_on_code_built_blueprint() -> None:
    cube = PartType("cube", "cube_blue.xml", (0.04, 0.04, 0.04), 20.0, 2, 0.04)
    ok = Blueprint("code", "<code>", {"cube": cube}, (
        Part("a", "cube", Pose((0.0, 0.0, 0.02))),
        Part("b", "cube", Pose((0.0, 0.0, 0.06)), depends_on=("a",)),
    ))
    validate_blueprint(ok)
    bad = Blueprint("code", "<code>", {"cube": cube}, (
        Part("a", "cube", Pose((0.0, 0.0, 0.02))),
        Part("b", "cube", Pose((0.0, 0.0, 0.06))),
    ))
    with pytest.raises(BlueprintError, match="rests on part 'a'"):
        validate_blueprint(bad)
    validate_blueprint(bad, check_geometry=False)


def test_candidate_pairs_match_brute_force() -> None:
    bp = load_blueprint(blueprint_file("airplane"))
    boxes = [part_box(p.pose, bp.part_types[p.type].size) for p in bp]

    def meet(a: Any, b: Any) -> bool:
        return all(abs(a.centre[k] - b.centre[k]) <= a.extent[k] + b.extent[k] + 2 * TOLERANCE
                   for k in range(3))

    brute = [(i, j) for i in range(len(boxes)) for j in range(i + 1, len(boxes)) if meet(boxes[i], boxes[j])]
    assert candidate_pairs(boxes) == brute


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(min_value=0, max_value=4), min_size=1, max_size=12),
       st.data())
def test_random_cube_stacks(heights: list[int], data: st.DataObject) -> None:
    """Columns of stacked cubes validate; dropping any one support is caught."""
    parts: list[dict[str, Any]] = []
    for c, h in enumerate(heights):
        for k in range(h + 1):
            parts.append({"id": f"c{c}_{k}", "type": "cube", "position": [0.045 * c, 0.0, 0.02 + 0.04 * k],
                          "depends_on": [f"c{c}_{k - 1}"] if k else []})
    doc = mutated(lambda d: d.update(parts=parts))
    bp = parse(doc)
    assert len(bp) == sum(h + 1 for h in heights)
    stacked = [p for p in parts if p["depends_on"]]
    if stacked:
        victim = data.draw(st.sampled_from(stacked))
        victim["depends_on"] = []
        err = error_of(doc)
        assert (err.part, err.field) == (victim["id"], "depends_on")


# ------------------------------------------------------------------------------------------
# files
# ------------------------------------------------------------------------------------------


def test_load_blueprint_file_errors(tmp_path: Path) -> None:
    cases = {
        "missing.yaml": None,
        "binary.yaml": b"\x00\x01\x02\xff\xfe",
        "latin1.yaml": "name: caf\xe9\n".encode("latin-1"),
        "empty.yaml": b"",
        "list.yaml": b"- 1\n- 2\n",
    }
    for name, content in cases.items():
        path = tmp_path / name
        if content is not None:
            path.write_bytes(content)
        with pytest.raises(BlueprintError) as info:
            load_blueprint(path)
        assert info.value.file == str(path) and "\n" not in str(info.value)
    with pytest.raises(BlueprintError, match="directory"):
        load_blueprint(tmp_path)


def test_deep_nesting_is_an_error_not_a_crash() -> None:
    err = error_of("name: x\nparts: " + "[" * 5000 + "]" * 5000 + "\n")
    assert err.file == "mini.yaml"
