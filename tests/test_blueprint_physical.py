"""Tests of youbotsim.blueprint.physical: its limits refuse what the physics cannot build, in a
blueprint author's terms, and agree with the numbers youbotsim.physics builds with."""

from __future__ import annotations

import math
import re

import pytest

from conftest import blueprint_file
from youbotsim.blueprint import load_blueprint, parse_blueprint
from youbotsim.blueprint import physical as P
from youbotsim.errors import BlueprintError, ConfigError

CUBES = """\
name: cubes
part_types:
  cube: {{model: {model}, size: [{sx}, {sy}, 0.04], tau: 20.0, supply: {supply}, grip_width: {grip}}}
parts:
  - {{id: a, type: cube, position: [{x}, {y}, 0.02]}}
"""


def cubes(model: str = "cube_blue.xml", sx: float = 0.04, sy: float = 0.04, supply: int = 2,
          grip: float = 0.04, x: float = 0.0, y: float = 0.0):  # noqa: ANN201 - a Blueprint
    return parse_blueprint(CUBES.format(model=model, sx=sx, sy=sy, supply=supply, grip=grip, x=x, y=y),
                           source="cubes.yaml")


def refusal(bp, robots: int = 2) -> BlueprintError:  # noqa: ANN001
    with pytest.raises(BlueprintError) as info:
        P.check_physical(bp, robots)
    return info.value


@pytest.mark.parametrize("name", ["square", "tower", "stairs"])
def test_shipped_physical_blueprints_pass(name: str) -> None:
    P.check_physical(load_blueprint(blueprint_file(name)), robots=4)


def test_the_abstract_airplane_is_refused_for_its_missing_models() -> None:
    err = refusal(load_blueprint(blueprint_file("airplane")))
    assert (err.kind, err.field) == ("part type", "model") and "models/parts" in err.message


@pytest.mark.parametrize(
    "kwargs, field, needle",
    [
        ({"sx": 0.002, "sy": 0.002, "grip": 0.002}, "grip_width", "14 mm"),
        ({"sx": 0.2, "sy": 0.2, "grip": 0.1}, "grip_width", "84 mm"),
        ({"sx": 10.0, "sy": 10.0, "grip": 0.04}, "size", "154 mm"),
        ({"supply": 2000}, "supply", "999"),
        ({"model": "nothing.xml"}, "model", "no part model"),
        ({"model": "beam.xml"}, "size", "collision box"),
    ],
)
def test_refusals_name_the_field_and_the_limit_in_user_terms(kwargs: dict, field: str, needle: str) -> None:
    err = refusal(cubes(**kwargs))
    assert err.field == field and needle in err.message
    assert not re.search(r"\b[A-Z][A-Z0-9]*_[A-Z0-9_]+\b", err.message)  # no CONSTANT_NAMES
    for internal in ("mount_gap", "TeamConfig", "set_finger", "layout_cache"):
        assert internal not in err.message


def test_part_types_must_share_one_grip_width() -> None:
    text = CUBES.format(model="cube_blue.xml", sx=0.04, sy=0.04, supply=1, grip=0.04, x=0.0, y=0.0)
    text = text.replace("parts:", "  red: {model: cube_red.xml, size: [0.04, 0.04, 0.04], tau: 1.0, "
                                  "supply: 1, grip_width: 0.03}\nparts:")
    err = refusal(parse_blueprint(text, source="two.yaml"))
    assert (err.part, err.field) == ("red", "grip_width") and "once" in err.message


# ------------------------------------------------------------------------------------------
# the numbers agree with the physics
# ------------------------------------------------------------------------------------------
def test_grip_range_is_the_robot_models() -> None:
    from youbotsim.physics import robot

    assert P.GRIP_SQUEEZE == robot.MOUNT_GAP_UNDERSIZE
    lo, hi = P.GRIP_WIDTH_RANGE
    spec = robot.load_robot_spec()
    robot.set_grip_width(spec, hi)  # the widest accepted grip builds
    with pytest.raises(ConfigError):
        robot.set_grip_width(spec, hi + 1e-4)
    with pytest.raises(ConfigError):
        robot.mount_gap_for_grip_width(lo)


def test_cache_width_limit_is_the_scenes() -> None:
    from youbotsim.physics import scene

    asset = scene.default_robot()
    geometry = scene.measure_robot(asset, 0.04)
    scene.layout_cache(cubes(sy=P.CACHE_PART_WIDTH_MAX, sx=0.2), scene.TeamConfig(), geometry)
    with pytest.raises(ConfigError):
        scene.layout_cache(cubes(sy=P.CACHE_PART_WIDTH_MAX + 1e-3, sx=0.2), scene.TeamConfig(), geometry)


def test_material_count_is_the_scenes() -> None:
    from youbotsim.physics import scene

    bp = cubes(supply=5)
    built = scene.build_team_scene(bp, scene.TeamConfig(n_robots=3))
    assert built.model.nmat == P.ARENA_MATERIALS + 3 * P.robot_materials() + 5 * 2


def test_a_structure_anywhere_builds() -> None:
    """No bound on where the structure is: the site plan puts the cache, the start rows and the
    map around it (issue #10: the square moved 1.5 m east and 1 m north)."""
    from youbotsim.physics import scene
    from youbotsim.skills.params import SkillParams
    from youbotsim.trial.deploy import deploy, scene_config

    bp = cubes(y=1.5)
    P.check_physical(bp, robots=4)
    names = [f"youbot{i}" for i in range(4)]
    site = deploy(bp, bp.source, names[:2], names[2:], SkillParams())
    scene.build_team_scene(bp, scene_config(site, names, None))



def test_a_part_that_would_topple_is_refused_naming_it(tmp_path) -> None:
    """A cube resting on the edge of another (its centre 25 mm off, over nothing) is refused
    by ``validate --physical`` with exit 2, naming the part and the field."""
    from youbotsim.cli.main import main

    text = """name: overhang
part_types:
  cube:
    model: cube_blue.xml
    size: [0.04, 0.04, 0.04]
    tau: 20.0
    supply: 3
    grip_width: 0.04
parts:
  - {id: base, type: cube, position: [0.0, 0.0, 0.02]}
  - {id: top, type: cube, position: [0.025, 0.0, 0.06], depends_on: [base]}
  - {id: ok, type: cube, position: [0.3, 0.0, 0.02]}
"""
    path = tmp_path / "overhang.yaml"
    path.write_text(text)
    with pytest.raises(BlueprintError, match="'top'.*position.*would topple"):
        P.check_physical(load_blueprint(path))
    assert main(["validate", "--physical", str(path)]) == 2


LEANING = """\
name: leaning
part_types:
  cube: {{model: cube_blue.xml, size: [0.04, 0.04, 0.04], tau: 20.0, supply: 3, grip_width: 0.04}}
parts:
  - {{id: c0, type: cube, position: [0.0, 0.0, 0.02]}}
  - {{id: c1, type: cube, position: [{x1}, 0.0, 0.06], depends_on: [c0]}}
  - {{id: c2, type: cube, position: [{x2}, 0.0, 0.10], depends_on: [c1]}}
"""


def test_a_leaning_stack_that_topples_together_is_refused_naming_the_part_placed() -> None:
    """Each cube 16 mm beyond the one below rests 4 mm inside its support, but c1 and c2
    together have their centre of mass 4 mm beyond c0's edge. On the physics (session gen2,
    ``run`` 1 + 1 seed 0 before this check) both fell when c2 was released: c1 47 mm and c2
    104 mm off, the structure not standing. The same stack at 12 and 20 mm passes and stood."""
    from youbotsim.blueprint.stability import unstable_loads, unstable_parts

    bp = parse_blueprint(LEANING.format(x1=0.016, x2=0.032), source="leaning.yaml")
    assert unstable_parts(bp) == []  # one by one, every cube is stable
    assert unstable_loads(bp) == [("c2", "c1", pytest.approx(0.004))]
    err = refusal(bp)
    assert (err.part, err.field) == ("c2", "position")
    assert "together with part 'c1'" in str(err) and "4 mm outside" in str(err)
    P.check_physical(parse_blueprint(LEANING.format(x1=0.012, x2=0.020), source="leaning-ok.yaml"))


PLANK = """\
name: plank
part_types:
  cube: {{model: cube.xml, size: [0.04, 0.04, 0.04], tau: 20.0, supply: 3, grip_width: 0.04}}
  plank: {{model: plank.xml, size: [0.32, 0.07, 0.04], tau: 30.0, supply: 1, grip_width: 0.024}}
parts:
  - {{id: post, type: cube, position: [0.0, 0.0, 0.02]}}
  - {{id: plank, type: plank, position: [0.015, 0.0, 0.06], depends_on: [post]}}
  - {{id: weight, type: cube, position: [0.155, 0.0, 0.1], depends_on: [plank]{extra}}}
  - {{id: counter, type: cube, position: [-0.125, 0.0, 0.1], depends_on: [plank]}}
"""


def test_a_load_is_judged_at_the_stages_a_build_can_reach() -> None:
    """A plank on a post, 5 mm inside it, with a cube at each end: finished, the two cubes
    balance, but placed first the far one tips plank and cube off the post; ordered after the
    counterweight it cannot be placed first."""
    from youbotsim.blueprint.stability import unstable_loads

    free = parse_blueprint(PLANK.format(extra=""), source="plank.yaml")
    loads = unstable_loads(free)
    # the plank with the cube tips off the post, and the post with both off its footprint
    assert [(placed, base) for placed, base, _ in loads] == [("weight", "plank"), ("weight", "post")]
    assert all(depth > 0.0 for *_, depth in loads)
    assert unstable_loads(parse_blueprint(PLANK.format(extra=", reach_first: [counter]"), source="plank.yaml")) == []
    # masses move the centre: a heavy plank keeps its load over the post
    assert unstable_loads(free, {"cube": 0.001, "plank": 1.0}) == []


@pytest.mark.slow
def test_the_leaning_stack_topples_on_the_physics(monkeypatch) -> None:
    """What the refusal spares a trial: the stack run past the check falls (~5 s)."""
    import youbotsim.trial.deploy as deploy
    from youbotsim.trial.runner import TrialConfig, run_trial

    bp = parse_blueprint(LEANING.format(x1=0.016, x2=0.032), source="leaning.yaml")
    monkeypatch.setattr(deploy, "check_physical", lambda *a, **k: None)
    rec = run_trial(TrialConfig(bp, 1, 1, seed=0, max_time=900.0))
    assert not rec["success"] and not rec["structure_standing"]
    assert {p["id"] for p in rec["parts"] if not p["standing"]} == {"c1", "c2"}


def test_a_part_heavier_than_the_arms_payload_is_refused(tmp_path, monkeypatch) -> None:
    from youbotsim import assets
    from youbotsim.blueprint import check_physical, load_blueprint
    from youbotsim.blueprint import physical as P

    parts = tmp_path / "parts"
    parts.mkdir()
    src = (assets.parts_dir() / "cube_blue.xml").read_text()
    (parts / "cube_blue.xml").write_text(src)
    heavy = src.replace('density="30"', 'density="200000"')
    assert heavy != src
    (parts / "heavy.xml").write_text(heavy)
    monkeypatch.setattr(P.assets, "parts_dir", lambda: parts)
    bp_file = tmp_path / "heavy.yaml"
    bp_file.write_text("name: heavy\npart_types:\n  c: {model: heavy.xml, size: [0.04, 0.04, 0.04], tau: 20.0, "
                       "supply: 1, grip_width: 0.04}\nparts:\n  - {id: a, type: c, position: [0, 0, 0.02]}\n")
    with pytest.raises(BlueprintError) as e:
        check_physical(load_blueprint(bp_file))
    assert e.value.field == "model" and "payload" in str(e.value) and "12.8 kg" in str(e.value)
    bp_file.write_text(bp_file.read_text().replace("heavy.xml", "cube_blue.xml"))
    check_physical(load_blueprint(bp_file))  # the foam cube (1.9 g) is fine


TILTED = """name: tilted
part_types:
  beam: {{model: beam.xml, size: [0.32, 0.07, 0.04], tau: 30, supply: 2, grip_width: 0.024}}
parts:
  - {{id: lean, type: beam, position: [0, 0, {z}], quaternion: {q}}}
"""


@pytest.mark.parametrize("angle", [0.05, 0.26, 0.7])
def test_a_part_standing_on_the_ground_on_an_edge_is_refused(angle: float) -> None:
    """A beam turned about its y axis, its lowest edge on the floor, passed every check and
    the trial stalled (a new user's probe): a box meets the floor with a face only when one of
    its axes is vertical, so it falls over when released."""
    hx, hz = 0.16, 0.02
    z = hx * math.sin(angle) + hz * math.cos(angle)  # the lowest edge on the floor
    q = [round(math.cos(angle / 2), 9), 0, round(math.sin(angle / 2), 9), 0]
    bp = parse_blueprint(TILTED.format(z=round(z, 6), q=q), source="tilted.yaml")
    with pytest.raises(BlueprintError, match=rf"'lean'.*quaternion.*on an edge or a corner, turned {math.degrees(angle):.1f} deg"):
        P.check_physical(bp)
    upright = parse_blueprint(TILTED.format(z=0.035, q=[0.70710678, 0.70710678, 0, 0]), source="side.yaml")
    from youbotsim.blueprint.stability import tilted_on_ground

    assert tilted_on_ground(upright) == []  # on its side: a face on the floor
