"""The arm's room in 3D (site/sweep.py): a placement's motions against the placed parts,
heights included, the raised carry pose, and the parts refused up front."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import blueprint_file

from youbotsim.blueprint import Blueprint, load_blueprint, parse_blueprint
from youbotsim.errors import BlueprintError
from youbotsim.generate import generate
from youbotsim.physics.robot import MOUNT_GAP_UNDERSIZE
from youbotsim.site import fingers as F
from youbotsim.site.reach import (
    TURN_MARGIN,
    ReachRobot,
    SiteGeometry,
    _plans,
    check_reach,
    descendants,
    group_clearance,
    held_grasps,
    placement_candidates,
)
from youbotsim.site.sweep import (
    SWEEP_CLEARANCE,
    Held,
    _overlaps,
    arm_shape,
    clear_carry,
    sweep_hits,
)
from youbotsim.skills.arm import CARRY_HEIGHT, carry_pose
from youbotsim.trial.deploy import check_deployable

HEAD = """name: t
part_types:
  blue_cube: {model: cube_blue.xml, size: [0.04, 0.04, 0.04], tau: 20.0, supply: 8, grip_width: 0.04}
parts:
"""


@pytest.fixture(scope="module")
def robot() -> ReachRobot:
    return ReachRobot.default()


@pytest.fixture(scope="module")
def stairs6() -> Blueprint:
    """The blueprint of the probe that found the gap: ``generate stairs --seed 11 --steps 6``
    (columns 9 mm apart, G_r from the palm rule)."""
    return generate("stairs", 11, {"steps": 6}).blueprint


def _worst(bp: Blueprint, part: str) -> set[str]:
    """Every part not ordered after ``part``: what may stand when it is placed."""
    return set(bp.ids) - descendants(bp)[part] - {part}


def _held(bp: Blueprint, part: str, grasp: np.ndarray) -> Held:
    return Held(grasp, tuple(bp.type_of(part).size))


# ------------------------------------------------------------------------------ geometry
def test_the_overlap_test_is_the_separating_axis_test() -> None:
    """The vectorized test gives the fingers' room check's answer pair by pair."""
    rng = np.random.default_rng(3)

    def rotation() -> np.ndarray:
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        return q * np.sign(np.linalg.det(q))

    n = 400
    c1, c2 = rng.normal(size=(n, 3)) * 0.08, rng.normal(size=(n, 3)) * 0.08
    R1 = np.array([rotation() if k % 3 else np.eye(3) for k in range(n)])
    R2 = np.array([rotation() if k % 4 else np.eye(3) for k in range(n)])
    h1, h2 = rng.uniform(0.005, 0.08, (n, 3)), rng.uniform(0.005, 0.08, (n, 3))
    for slack in (0.0, 0.001):
        got = _overlaps(c1, R1, h1, c2, R2, h2, slack)
        want = [F._boxes_overlap(c1[k], R1[k], h1[k], c2[k], R2[k], h2[k], slack) for k in range(n)]
        assert got.tolist() == want
        assert 0 < int(got.sum()) < n  # both answers occur


def test_the_arm_shape_is_the_robot_models(robot: ReachRobot) -> None:
    """Every collision geom of the arm chain and none of the base; the fingers held as far
    open as the part's grip width puts them; below the tool point the held cube (grasped at
    its centre) or the open fingertips (site/fingers.py's number) reach lowest."""
    import mujoco

    shape = arm_shape(0.04)
    m = shape.model
    names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in shape.geoms}
    assert {"finger_pad_l", "finger_pad_r", "finger_l_collision", "finger_r_collision",
            "gripper_palm_collision", "arm_link_4_collision"} <= names
    assert "base_collision" not in names
    assert shape.finger_hold == pytest.approx(0.5 * MOUNT_GAP_UNDERSIZE)
    bp = parse_blueprint(HEAD + "  - {id: a, type: blue_cube, position: [0, 0, 0.02]}\n", "t.yaml")
    g = held_grasps(bp, "blue_cube", robot.params)[0]
    assert shape.depth_below_tool(carry_pose(robot.ik, g), _held(bp, "a", g)) == pytest.approx(0.02, abs=1e-6)
    assert shape.depth_below_tool(carry_pose(robot.ik), None) == pytest.approx(F.FINGERTIP_BELOW, abs=1e-6)


@pytest.mark.parametrize("name", ["stairs", "tower"])
def test_the_carry_pose_stays_inside_the_turning_circle(robot: ReachRobot, name: str) -> None:
    """The drives the sweep leaves to the navigation map (to the approach pose, from the
    retreat pose) end and start where the robot may turn: its covering circle keeps
    TURN_MARGIN from every part. The carry pose with a held part, at the default height and
    at the highest the arm reaches, stays inside that circle in plan view, whatever the part
    stands beside."""
    bp = load_blueprint(blueprint_file(name))
    ptype = bp.parts[0].type
    shape = arm_shape(float(bp.part_types[ptype].grip_width))
    for g in held_grasps(bp, ptype, robot.params):
        for height in (None, 0.24):
            q = carry_pose(robot.ik, g, height=height)
            c, R, h, T = shape.boxes(q, (0.0, 0.0, 0.0), shape.finger_hold)
            hc, hR, hh = _held(bp, bp.parts[0].id, g).box(T)
            c, R, h = np.vstack([c, hc]), np.concatenate([R, hR[None]]), np.vstack([h, hh])
            corners = _corners(c, R, h)
            assert float(np.hypot(corners[..., 0], corners[..., 1]).max()) < robot.radius + TURN_MARGIN


def _corners(c: np.ndarray, R: np.ndarray, h: np.ndarray) -> np.ndarray:
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    return c[:, None, :] + np.einsum("nij,nkj->nki", R, signs[None] * h[:, None, :])


# ------------------------------------------------------------- the case that used to fail
def test_driving_in_beside_a_column_as_tall_as_the_target_strikes_it_and_a_raised_carry_clears(
        robot: ReachRobot, stairs6: Blueprint) -> None:
    """The top of the 5-high stair (s4_k4) once its 5-high neighbour (s5 up to s5_k4) stands:
    from the diagonal stations the carry pose, 55 mm short of the target, holds the cube at
    0.18-0.22 m over the neighbour's top (0.20 m). Those plans strike s5_k4 driving in at the
    default carry; the candidates keep them with the carry raised just over it (its top, the
    clearance and the cube's half height below the tool) and straight drives, and each
    candidate, swept as it will run, strikes nothing placed."""
    bp, part = stairs6, "s4_k4"
    geo = SiteGeometry.of(bp)
    placed = _worst(bp, part)
    assert {"s5_k4", "s4_k3"} <= placed and "s5_k5" not in placed
    g = held_grasps(bp, "red_cube", robot.params)[0]
    shape, held = arm_shape(0.04), _held(bp, part, g)
    boxes = {q: geo.part_boxes[q] for q in placed}
    struck = []
    for plan, _cost, (approach, retreat) in _plans(bp, part, robot, g, geo):
        hits = sweep_hits(shape, robot.ik, robot.params, plan, held, approach, retreat, boxes, geo.tops[part])
        if hits.get("s5_k4") == "drive_in":
            struck.append(plan)
    assert struck  # the drive in of the old code
    need = math.ceil((geo.tops["s5_k4"] + SWEEP_CLEARANCE + 0.02) * 1e3) / 1e3
    cands = placement_candidates(bp, part, robot, placed, T_tool_part=g, geometry=geo)
    raised = [c for c in cands if c.carry_height is not None]
    assert raised and {c.carry_height for c in raised} == {need}
    assert need > CARRY_HEIGHT and all(c.straight for c in raised)
    for c in cands:
        hits = sweep_hits(shape, robot.ik, robot.params, c.plan, held, c.approach, c.retreat, boxes, geo.tops[part],
                          c.carry_height, c.straight)
        assert hits == {}, (c.plan.approach_yaw, hits)
    assert check_reach(bp, robot) == []


@pytest.mark.parametrize("name", ["square", "tower"])
def test_placements_over_low_parts_are_left_as_they_were(robot: ReachRobot, name: str) -> None:
    """Where nothing stands in the way of the carried part, the best candidate of every part
    keeps the default carry pose and the grid drives, even in the worst case the team may
    meet (everything not ordered after it standing)."""
    bp = load_blueprint(blueprint_file(name))
    geo = SiteGeometry.of(bp)
    for part in bp.ids:
        for g in held_grasps(bp, bp.part(part).type, robot.params):
            best = placement_candidates(bp, part, robot, _worst(bp, part), T_tool_part=g, geometry=geo,
                                        sweep=False, limit=1)[0]
            kept = placement_candidates(bp, part, robot, _worst(bp, part), T_tool_part=g, geometry=geo, limit=1)
            assert kept[0].plan is best.plan and (kept[0].carry_height, kept[0].straight) == (None, False)


def test_the_shipped_stairs_lose_only_moves_at_the_station_beside_a_taller_stair(robot: ReachRobot) -> None:
    """In the shipped stairs (columns 20 mm apart, G_r empty) a stair may be taller than its
    neighbour's target when that is placed. From the ends of the row the joint-space descent
    swings the cube up to 26 mm towards the taller stair, over its top corner by less than the
    clearance, and folding the empty arm swings a finger past it: those best candidates are
    dropped (the next, from the side, is clear), in the worst case only; the shipped trial
    (the digest's) does not meet it."""
    bp = load_blueprint(blueprint_file("stairs"))
    geo = SiteGeometry.of(bp)
    dropped = set()
    for part in bp.ids:
        placed = _worst(bp, part)
        for g in held_grasps(bp, bp.part(part).type, robot.params):
            best = placement_candidates(bp, part, robot, placed, T_tool_part=g, geometry=geo, sweep=False, limit=1)[0]
            kept = placement_candidates(bp, part, robot, placed, T_tool_part=g, geometry=geo, limit=1)
            assert kept and (kept[0].carry_height, kept[0].straight) == (None, False)
            if kept[0].plan is best.plan:
                continue
            dropped.add(part)
            hits = sweep_hits(arm_shape(0.04), robot.ik, robot.params, best.plan, _held(bp, part, g), best.approach,
                              best.retreat, {q: geo.part_boxes[q] for q in placed}, geo.tops[part])
            assert hits and all(st in ("above", "carry_empty") and geo.tops[q] > geo.tops[part] for q, st in hits.items())
    assert dropped == {"s1_top", "s2_base", "s3_base0"}


def test_a_group_takes_one_carry_for_its_plans_and_names_what_it_would_strike(
        robot: ReachRobot, stairs6: Blueprint) -> None:
    """The executor asks a candidate group (the part either way round) just before it tries
    it: the plans that clear, with the highest carry any of them needs; or why none does."""
    bp, part = stairs6, "s4_k4"
    geo = SiteGeometry.of(bp)
    placed = frozenset(_worst(bp, part))
    g = held_grasps(bp, "red_cube", robot.params)[0]
    raised = [c for c in placement_candidates(bp, part, robot, placed, T_tool_part=g, geometry=geo)
              if c.carry_height is not None]
    way = group_clearance(bp, part, robot, [raised[0].plan], g, raised[0].approach, raised[0].retreat, placed, geo)
    assert not isinstance(way, str)
    assert way[1] == raised[0].carry_height and way[2] is True
    # one more cube on the neighbour (not allowed by G_r: the palm rule orders it after): no
    # carry the arm reaches clears a 6-high column beside a 5-high target
    way = group_clearance(bp, part, robot, [raised[0].plan], g, raised[0].approach, raised[0].retreat,
                          placed | {"s5_k5"}, geo)
    assert isinstance(way, str) and "s5_k5" in way and "would strike" in way


# ------------------------------------------------------------------------ refused up front
def test_a_cube_beside_a_taller_column_is_refused_naming_both(robot: ReachRobot, tmp_path: Path) -> None:
    """A floor cube 9 mm beside a 2-high column, in no order: the plan-view checks let it
    through (the base stands clear, the fingers close along the row), but lowering the cube
    the arm passes over the column's top from every station. Refused up front, the field and
    the remedy named; ordering the cube before the column's top (what the message says) is
    accepted."""
    parts = ("  - {id: a, type: blue_cube, position: [0, 0, 0.02]}\n"
             "  - {id: b0, type: blue_cube, position: [0.049, 0, 0.02]}\n"
             "  - {id: b1, type: blue_cube, position: [0.049, 0, 0.06], depends_on: [b0]}\n")
    f = tmp_path / "bp.yaml"
    f.write_text(HEAD + parts)
    bp = load_blueprint(f)
    assert F.finger_problems(bp) == []
    with pytest.raises(BlueprintError) as e:
        check_deployable(bp, str(f), robot)
    assert e.value.part == "a" and e.value.field == "reach_first"
    assert "would strike" in str(e.value) and "b1" in str(e.value) and str(f) in str(e.value)
    f.write_text(HEAD + parts.replace("depends_on: [b0]}", "depends_on: [b0], reach_first: [a]}"))
    check_deployable(load_blueprint(f), str(f), robot)


def test_clear_carry_without_placed_parts_changes_nothing(robot: ReachRobot, stairs6: Blueprint) -> None:
    bp, part = stairs6, "s4_k4"
    geo = SiteGeometry.of(bp)
    g = held_grasps(bp, "red_cube", robot.params)[0]
    plan, _cost, (approach, retreat) = _plans(bp, part, robot, g, geo)[0]
    way = clear_carry(arm_shape(0.04), robot.ik, robot.params, plan, _held(bp, part, g), approach, retreat,
                      {q: b for q, b in geo.part_boxes.items() if q != part}, (), geo.tops[part])
    assert (way.carry_height, way.straight, way.clear) == (None, False, True)


def test_the_executor_resolves_a_group_when_it_tries_it(robot: ReachRobot, stairs6: Blueprint,
                                                        tmp_path: Path) -> None:
    """The executor's placement of s4_k4 with s5 standing 5 high: the groups come in the
    plan-view ranking as before and each gets its carry only when it is next to be tried (one
    assembly robot: the best one at once); a resolved group's plans strike nothing placed at
    that carry, and those that go over s5_k4 carry the cube raised. With s5 lower, the best
    group keeps the default carry and the grid drives."""
    from youbotsim.executor.actions import CandidatePlacement
    from youbotsim.executor.executor import TeamExecutor
    from youbotsim.physics.scene import build_team_scene
    from youbotsim.physics.world import World
    from youbotsim.skills.base import HeldPart
    from youbotsim.skills.params import SkillParams
    from youbotsim.team import agents as A
    from youbotsim.trial.deploy import deploy, scene_config

    bp = stairs6
    names = ["youbot0", "youbot1"]
    site = deploy(bp, "stairs6", names[:1], names[1:], SkillParams())
    scene = build_team_scene(bp, scene_config(site, names, None))
    g = held_grasps(bp, "red_cube", SkillParams())[0]

    def placement(placed: set[str]) -> CandidatePlacement:
        ex = TeamExecutor(World(scene, seed=0), bp, A.Team(("youbot0",), ("youbot1",), tuple(scene.cache.center)), site=site)
        state = ex.agents["youbot0"].state
        for part in [p for p in bp.ids if p in placed]:  # file order: supports first
            state.place(part)
        ex.contexts["youbot0"].held = HeldPart("red_cube_00/", "red_cube", g)
        skill, outcome = ex._start_place("youbot0", A.Place(1, "s4_k4"), 0.0)
        assert isinstance(skill, CandidatePlacement) and outcome is None
        return skill

    worst = _worst(bp, "s4_k4")
    skill = placement(worst)
    # one assembly robot: it goes with the best group at once, resolved; the rest wait
    assert skill._resolved == {skill._k} and len(skill.groups) > 1
    assert skill.place is not None and skill.place.carry_height == skill.groups[skill._k][3]
    assert all(skill.groups[k][3:] == (None, False) for k in skill._left)
    for k in list(skill._left):
        skill._usable(k)
    skill._left.append(skill._k)
    geo = site.geometry
    boxes = {q: geo.part_boxes[q] for q in worst}
    raised = 0
    for k in skill._left:
        plans, approach, retreat, height, straight = skill.groups[k]
        raised += height is not None
        for plan in plans:
            hits = sweep_hits(arm_shape(0.04), robot.ik, robot.params, plan, _held(bp, "s4_k4", g), approach, retreat,
                              boxes, geo.tops["s4_k4"], height, straight)
            assert hits == {}
    assert raised and skill._left
    low = placement(worst - {"s5_k3", "s5_k4"})
    assert low.place is not None and low.groups[low._k][3:] == (None, False)


# ----------------------------------------------------------------------- on the physics
@pytest.mark.slow
def test_the_tall_stairs_of_the_probe_stand(stairs6: Blueprint) -> None:
    """``generate stairs --seed 11 --steps 6`` at 1 + 1, seed 0: before the sweep the fingers
    knocked the 5-high column over while the robot drove in to place the top of its neighbour
    (t = 1378 s; s5_k4 and s5_k5 out of tolerance). Now every cube is placed and stands where
    it was set (ground truth at the end)."""
    import youbotsim as ys

    record = ys.make(stairs6, assembly=1, delivery=1, seed=0, max_time=2400.0).run()
    assert record.success, record.failure
    assert all(p.standing for p in record.parts)
    # none of them pushed after its placement: the error at the end is the error at the release
    for p in record.parts:
        assert p.position_error_m < p.error_at_place_m + 1e-3, p.id
