"""Pick from the cache and place at a pose (youbotsim.skills.pick, .place, .arm, .base) on the
physics, judged by ground truth; plus the geometry helpers and traffic between two robots.

Physics runs are seeded (localization noise and latency on); each takes a few seconds.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from conftest import blueprint_file

from youbotsim.blueprint import Pose, load_blueprint
from youbotsim.errors import PlanningError
from youbotsim.motion.ik import ArmIK
from youbotsim.motion.navigation import NavGoal
from youbotsim.physics.scene import TeamConfig, build_team_scene
from youbotsim.skills.arm import carry_pose, grasp_tool_pose, outward_yaw, pose_matrix, station_facing
from youbotsim.skills.base import Navigate, SkillStatus
from youbotsim.skills.params import SkillParams
from youbotsim.skills.pick import PickFromCache
from youbotsim.skills.place import PlaceAtPose
from youbotsim.skills.scenario import make_context, square_blueprint
from youbotsim.physics.world import World, WorldConfig


def _run(world: World, robot: str, skill, limit: float = 120.0) -> None:
    t_end = world.t + limit
    while not skill.done and world.t < t_end:
        world.tick({robot: skill.step})
    assert skill.done, f"{skill.name} still running at t={world.t:.1f} s"


def _settle(world: World, seconds: float = 1.0) -> None:
    for _ in range(int(seconds / world.control_period)):
        world.tick({})


def test_pick_beam_from_cache_and_place_it_within_5_mm_and_3_deg() -> None:
    bp = square_blueprint()
    w = World(build_team_scene(bp, TeamConfig(n_robots=1)), WorldConfig(), seed=7)
    ctx = make_context(w, "youbot0", SkillParams())
    slot = w.scene.cache.slots[0]
    target = bp.parts[0].pose  # l0_south
    t0 = time.perf_counter()
    pick = PickFromCache(ctx, slot)
    _run(w, "youbot0", pick)
    assert pick.status == SkillStatus.SUCCEEDED, pick.reason
    assert w.parts_touching_fingers("youbot0") == {slot.part_name}
    assert not w.part_touches_floor(slot.part_name)
    place = PlaceAtPose(ctx, target)
    _run(w, "youbot0", place)
    assert place.status == SkillStatus.SUCCEEDED, place.reason
    _settle(w)
    dp, dang = w.placement_error(slot.part_name, target)
    rtf = w.t / (time.perf_counter() - t0)
    print(f"\npick+place: error {dp * 1e3:.2f} mm, {math.degrees(dang):.2f} deg; "
          f"{w.t:.1f} s simulated, {rtf:.0f}x real time")
    assert dp < 0.005 and dang < math.radians(3.0)
    assert w.part_at_rest(slot.part_name) and w.part_touches_floor(slot.part_name)
    assert not w.parts_touching_fingers("youbot0")


def test_place_a_cube_on_another_cube() -> None:
    bp = load_blueprint(blueprint_file("stairs"))
    sc = build_team_scene(bp, TeamConfig(n_robots=1))
    data = sc.make_data()
    blue = sc.cache.of_type("blue_cube")
    bottom = Pose((-0.045, 0.0, 0.02))
    sc.set_part_pose(data, blue[1].part_name, bottom)  # initial condition: one cube stands there
    w = World(sc, WorldConfig(), seed=3, data=data)
    ctx = make_context(w, "youbot0", SkillParams())
    top = Pose((-0.045, 0.0, 0.06))
    pick = PickFromCache(ctx, blue[0])
    _run(w, "youbot0", pick)
    assert pick.status == SkillStatus.SUCCEEDED, pick.reason
    place = PlaceAtPose(ctx, top)
    _run(w, "youbot0", place)
    assert place.status == SkillStatus.SUCCEEDED, place.reason
    _settle(w)
    dp, dang = w.placement_error(blue[0].part_name, top)
    db, _ = w.placement_error(blue[1].part_name, bottom)
    print(f"\ncube on cube: top {dp * 1e3:.2f} mm, {math.degrees(dang):.2f} deg; bottom moved {db * 1e3:.2f} mm")
    assert dp < 0.005 and dang < math.radians(3.0) and db < 0.002
    assert not w.part_touches_floor(blue[0].part_name)  # it rests on the other cube


def test_pick_with_nothing_in_the_slot_reports_grasp_missed() -> None:
    bp = square_blueprint()
    sc = build_team_scene(bp, TeamConfig(n_robots=1))
    data = sc.make_data()
    slot = sc.cache.slots[0]
    sc.set_part_pose(data, slot.part_name, Pose((2.0, 2.0, 0.02)))  # the slot is empty
    w = World(sc, WorldConfig(), seed=0, data=data)
    pick = PickFromCache(make_context(w, "youbot0", SkillParams()), slot)
    _run(w, "youbot0", pick)
    assert pick.status == SkillStatus.FAILED and "grasp missed" in (pick.reason or "")


def test_two_robots_sent_to_the_same_cell_do_not_pass_through_each_other() -> None:
    sc = build_team_scene(square_blueprint(), TeamConfig(n_robots=2))
    w = World(sc, WorldConfig(), seed=0)
    p = SkillParams(nav_blocked_timeout=8.0)
    goal = NavGoal((0.0, 1.6, math.pi / 2))
    skills = {"youbot0": Navigate(make_context(w, "youbot0", p, priority=1.0), goal),
              "youbot1": Navigate(make_context(w, "youbot1", p), goal)}
    start = {n: w.truth_base_pose(n)[:2] for n in skills}
    d_min = math.inf
    while w.t < 25.0 and not all(s.done for s in skills.values()):
        w.tick({n: s.step for n, s in skills.items()})
        d = float(np.linalg.norm(w.truth_base_pose("youbot0")[:2] - w.truth_base_pose("youbot1")[:2]))
        d_min = min(d_min, d)
    print(f"\nsame cell: closest base centres {d_min:.3f} m; "
          + ", ".join(f"{n}: {s.status.value} ({s.reason})" for n, s in skills.items()))
    assert w.robot_collisions == []
    assert d_min > 0.6  # the bases are 0.57 m long: no overlap, with margin
    assert sum(s.status == SkillStatus.SUCCEEDED for s in skills.values()) <= 1
    for n in skills:  # both really tried: each came closer to the cell
        end = w.truth_base_pose(n)[:2]
        assert np.linalg.norm(end - goal.base_pose[:2]) < np.linalg.norm(start[n] - goal.base_pose[:2]) - 0.1


def test_geometry_helpers() -> None:
    ik = ArmIK()
    q = carry_pose(ik)
    T = ik.tool_pose(q, (0.0, 0.0, 0.0))
    assert T[2, 2] == pytest.approx(-1.0, abs=1e-6)  # top-down
    assert outward_yaw((0.0, -0.125)) == pytest.approx(math.pi / 2)
    assert abs(outward_yaw((0.125, 0.0))) == pytest.approx(math.pi)
    x, y, yaw = station_facing((1.0, 0.0, 0.0), 0.0, 0.2, 0.167)
    assert (x, y, yaw) == pytest.approx((1.0 - 0.367, 0.0, 0.0))
    T_part = pose_matrix(Pose((0.3, 0.0, 0.02)))
    a, b = grasp_tool_pose(T_part, (0, 0, 0.008), False), grasp_tool_pose(T_part, (0, 0, 0.008), True)
    assert np.allclose(a[:3, 3], b[:3, 3]) and np.allclose(a[:3, 1], -b[:3, 1])


def test_unreachable_placement_fails_at_construction() -> None:
    sc = build_team_scene(square_blueprint(), TeamConfig(n_robots=1))
    w = World(sc, WorldConfig(), seed=0)
    ctx = make_context(w, "youbot0", SkillParams())
    with pytest.raises(PlanningError):
        PlaceAtPose(ctx, Pose((0.0, 0.0, 0.02)))  # holds nothing


def test_tower_top_layer_plans_a_reachable_high_placement() -> None:
    """Layer 5 of the tower (grasp 0.228 m) is above the top-down ceiling for the usual
    pre-place and lift: the skill plans the high way (pitched approach and withdraw), from a
    station the navigator accepts, for a centred and an off-centre (handoff) grasp; layer 4
    keeps the usual way with a shorter lift. Geometry only (the physics: the tower trial)."""
    from youbotsim.skills.arm import inv
    from youbotsim.skills.base import HeldPart

    bp = load_blueprint(blueprint_file("tower"))
    w = World(build_team_scene(bp, TeamConfig(n_robots=1)), WorldConfig(), seed=0)
    ctx = make_context(w, "youbot0", SkillParams())
    for offset in (0.0, 0.035):
        ctx.held = HeldPart("beam_00/", "beam", inv(grasp_tool_pose(np.eye(4), (offset, 0.0, 0.008), False)))
        top = PlaceAtPose(ctx, bp.part("l5_east").pose)
        assert top.high
        z_target = top.T_tool_target[2, 3]
        assert z_target == pytest.approx(0.228, abs=1e-6)
        # the base centre stays more than the team's 0.30 m (+ a 0.05 m grid cell's half) from
        # the structure's outer edge (x = 0.16 m); it faces the structure square to the part
        assert top.station[0] - 0.16 > 0.325
        assert abs(abs(top.station[2]) - math.pi) < 1e-9
        # carried in and over the target high and pitched, then down to a short level stroke
        T_over = top._approach_plan[1]
        assert T_over[2, 3] - z_target >= 0.045 and np.allclose(T_over[:2, 3], top.T_tool_target[:2, 3])
        T_last = top._approach_plan[-1]
        assert T_last[2, 2] == pytest.approx(-1.0, abs=1e-9) and 0.005 <= T_last[2, 3] - z_target <= 0.0101
        # withdraw ends with the lowest fingertip corner (0.012 m below the tool point, 0.0325 m
        # out along the closing axis) above the beam's top (0.012 m above the grasp point)
        T_end = top._withdraw_plan[-1]
        pitch = math.acos(-T_end[2, 2])
        assert T_end[2, 3] - 0.012 * math.cos(pitch) - 0.0325 * math.sin(pitch) > z_target + 0.012 + 0.003
        ctx.held = HeldPart("beam_00/", "beam", inv(grasp_tool_pose(np.eye(4), (offset, 0.0, 0.008), False)))
        l4 = PlaceAtPose(ctx, bp.part("l4_north").pose)
        assert not l4.high and l4._withdraw_plan[0][2, 3] - l4.T_tool_target[2, 3] >= 0.035
