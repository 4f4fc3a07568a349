"""The site plan and the placement candidates (plan only, no physics), and the slow trials of
issue #10's fixture blueprints."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from conftest import REPO, blueprint_file
from youbotsim.blueprint import load_blueprint, parse_blueprint
from youbotsim.errors import BlueprintError
from youbotsim.motion.planar import angle_distance
from youbotsim.site.footprint import Rect, clusters, part_rect, points_rects_distance, rects_overlap
from youbotsim.site.plan import HOME_EXTRA, NAV_MARGIN, plan_site
from youbotsim.site.reach import (
    MAP_RESOLUTION,
    PART_CLEARANCE,
    ReachRobot,
    SiteGeometry,
    blocking_parts,
    check_reach,
    held_grasps,
    map_cells,
    placement_candidates,
)

FIXTURES = REPO / "tests" / "data" / "site"
#: (file, assembly robots, delivery robots): issue #10's cases and the shipped blueprints
CASES = [
    (FIXTURES / "one_beam.yaml", 1, 1),
    (FIXTURES / "one_beam_45.yaml", 1, 1),
    (FIXTURES / "square_moved.yaml", 1, 1),
    (FIXTURES / "two_squares.yaml", 2, 2),
    (FIXTURES / "cabin_turned.yaml", 2, 1),
    (blueprint_file("square"), 1, 1),
    (blueprint_file("tower"), 2, 2),
    (blueprint_file("stairs"), 1, 1),
    (blueprint_file("tower"), 3, 3),
]


@pytest.fixture(scope="module")
def robot() -> ReachRobot:
    return ReachRobot.default()


def _names(na: int, nd: int) -> tuple[list[str], list[str]]:
    names = [f"youbot{i}" for i in range(na + nd)]
    return names[:na], names[na:]


# ---------------------------------------------------------------------------- footprints
def test_footprints_distances_and_structures() -> None:
    a = Rect((0.0, 0.0), (1.0, 0.5), 0.0)
    assert points_rects_distance(np.array([[2.0, 0.0], [0.0, 0.0], [2.0, 1.5]]), [a]).tolist() == \
        pytest.approx([1.0, 0.0, math.sqrt(2.0)])
    b = Rect((2.05, 0.0), (1.0, 0.5), math.pi / 4)
    assert rects_overlap(a, b)
    assert not rects_overlap(a, Rect((3.0, 0.0), (0.5, 0.5), 0.3))
    # two groups: the first two rectangles 0.1 m apart, the third 2 m away
    rs = [Rect((0.0, 0.0), (0.5, 0.5)), Rect((1.1, 0.0), (0.5, 0.5)), Rect((3.6, 0.0), (0.5, 0.5))]
    assert clusters(rs, 0.5) == [[0, 1], [2]]
    bp = load_blueprint(FIXTURES / "one_beam_45.yaml")
    r = part_rect(bp, "beam")
    assert r.half == pytest.approx((0.16, 0.035)) and r.yaw == pytest.approx(math.pi / 4)


# ---------------------------------------------------------------------------- the plan
@pytest.mark.parametrize("path,na,nd", CASES, ids=lambda v: getattr(v, "stem", str(v)))
def test_site_plan_keeps_everything_apart(path: Path, na: int, nd: int, robot: ReachRobot) -> None:
    """Homes, giver stations and waiting poses keep clear of every placement station's drive
    points, of the cache's pick stations and of each other; the cache is clear of the build
    areas; the start poses are apart and off everything; the plan is deterministic."""
    bp = load_blueprint(path)
    asm, dlv = _names(na, nd)
    site = plan_site(bp, asm, dlv, robot)
    again = plan_site(bp, asm, dlv, robot)
    assert site.homes == again.homes and site.waits == again.waits and site.start_poses == again.start_poses
    assert set(site.homes) == set(asm) and len(site.waits) == na * nd
    r = robot.radius
    W = site.work_points
    assert len(W) > 0
    own = [site.homes[a][:2] for a in asm] + [site.cells[a].giver_station[:2] for a in asm]
    own += [w[:2] for w in site.waits.values()]
    pts = np.array(own)
    d = np.min(np.linalg.norm(pts[:, None, :] - W[None, :, :], axis=2), axis=1)
    assert d.min() >= 2 * r + HOME_EXTRA - 1e-9
    # robots' poses of different assembly robots apart
    for i, a in enumerate(asm):
        mine = np.array([site.homes[a][:2], site.cells[a].giver_station[:2]] + [site.waits[(x, a)][:2] for x in dlv])
        for b in asm[i + 1:]:
            theirs = np.array([site.homes[b][:2], site.cells[b].giver_station[:2]] + [site.waits[(x, b)][:2] for x in dlv])
            assert np.min(np.linalg.norm(mine[:, None] - theirs[None], axis=2)) >= 2 * r + NAV_MARGIN - 1e-9
    # the cache island clear of every build area
    c, h = site.cache_center, site.cache_half
    island = Rect(c, h)
    for a in site.build_areas:
        assert not rects_overlap(island, Rect(a.center, a.half_extents, a.yaw))
    # one build area per structure, each holding its parts
    assert len(site.build_areas) == len(site.geometry.structures)
    for pid, rect in site.geometry.rects.items():
        area = site.build_areas[site.geometry.structure_of[pid]]
        assert points_rects_distance(rect.corners(), [Rect(area.center, area.half_extents, area.yaw)]).max() < 1e-9
    starts = np.array([p[:2] for p in site.start_poses.values()])
    assert len(starts) == na + nd
    gaps = np.linalg.norm(starts[:, None] - starts[None], axis=2) + np.eye(len(starts)) * 9
    assert gaps.min() >= 2 * r
    assert np.min(np.linalg.norm(starts[:, None] - W[None], axis=2)) >= 2 * r


def test_shipped_blueprints_get_todays_layout(robot: ReachRobot) -> None:
    """The planner gives the square and the tower the layout the team had: the cache south,
    about 2.4 m out; assembly robots west (and east) about 1.7 m out, facing outward."""
    sq = plan_site(load_blueprint(blueprint_file("square")), ["a"], ["d"], robot)
    assert sq.cache_center[0] == pytest.approx(0.0) and -2.6 < sq.cache_center[1] < -2.2
    x, y, yaw = sq.homes["a"]
    assert x == pytest.approx(-1.76, abs=0.1) and abs(y) < 1e-6 and angle_distance(yaw, math.pi) < 1e-6
    tw = plan_site(load_blueprint(blueprint_file("tower")), ["a0", "a1"], ["d0", "d1"], robot)
    xs = sorted(h[0] for h in tw.homes.values())
    assert xs[0] < -1.5 and xs[1] > 1.5


def test_cache_goes_where_the_site_section_says(robot: ReachRobot) -> None:
    base = (FIXTURES / "one_beam.yaml").read_text()
    bp = parse_blueprint(base + "site:\n  cache_center: [0.0, 3.0]\n", "x.yaml")
    assert plan_site(bp, ["a"], ["d"], robot).cache_center == (0.0, 3.0)
    east = plan_site(parse_blueprint(base + "site:\n  cache_side: east\n", "x.yaml"), ["a"], ["d"], robot)
    assert east.cache_center[0] > 1.0 and east.cache_center[1] == pytest.approx(0.0)
    with pytest.raises(BlueprintError, match="site.cache_center"):
        plan_site(parse_blueprint(base + "site:\n  cache_center: [0.0, 0.4]\n", "x.yaml"), ["a"], ["d"], robot)


@pytest.mark.parametrize("extra,field", [
    ("site:\n  cache_sde: east\n", "site.cache_sde"),
    ("site:\n  cache_side: up\n", "site.cache_side"),
    ("site:\n  cache_center: [1, 2, 3]\n", "site.cache_center"),
    ("site:\n  cache_center: [0, 200]\n", "site.cache_center"),
    ("site:\n  cache_center: [3, 0]\n  cache_side: east\n", "site.cache_side"),
    ("site: [1, 2]\n", "site"),
])
def test_bad_site_sections_are_refused_naming_the_field(extra: str, field: str) -> None:
    base = (FIXTURES / "one_beam.yaml").read_text()
    with pytest.raises(BlueprintError) as info:
        parse_blueprint(base + extra, "x.yaml")
    assert info.value.field == field


def test_airplane_site_plans(robot: ReachRobot) -> None:
    """The 183-part airplane's site plans (its speed: experiments/benchmarks/bench_site.py)."""
    bp = load_blueprint(blueprint_file("airplane"))
    site = plan_site(bp, [f"a{i}" for i in range(4)], [f"d{i}" for i in range(4)], robot)
    assert len(site.homes) == 4 and site.cache_center[1] < -3.0


# ---------------------------------------------------------------------------- candidates
def test_a_lone_beam_is_placed_from_across_it(robot: ReachRobot) -> None:
    """Issue #10: the straight-in heading of a beam at the structure's centre runs along the
    beam, whose end is too close; the candidates face across it (yaw 0 and 45 degrees)."""
    for name, yaw in (("one_beam", 0.0), ("one_beam_45", math.pi / 4)):
        bp = load_blueprint(FIXTURES / f"{name}.yaml")
        cands = placement_candidates(bp, "beam", robot)
        assert cands
        best = cands[0]
        assert angle_distance(best.station[2], yaw + math.pi / 2) < 1e-6 or \
            angle_distance(best.station[2], yaw - math.pi / 2) < 1e-6
        geo = SiteGeometry.of(bp)
        cells = map_cells(np.array([c.station[:2] for c in cands]))
        assert points_rects_distance(cells, list(geo.rects.values())).min() > PART_CLEARANCE
        assert [c.cost for c in cands] == sorted(c.cost for c in cands)


def test_candidates_cover_every_grasp_and_clear_placed_parts(robot: ReachRobot) -> None:
    bp = load_blueprint(blueprint_file("square"))
    grasps = held_grasps(bp, "beam", robot.params)
    assert len(grasps) == 4  # either half of the grip area, the tool either way along the beam
    placed = {"l0_south", "l0_north", "l1_west"}
    for g in grasps:
        cands = placement_candidates(bp, "l1_east", robot, placed, T_tool_part=g)
        assert cands
        for c in cands:
            assert not blocking_parts(bp, c, robot) & placed
            # the plan's tool pose holds the part as grasped
            T = c.plan.T_world_tool @ g
            assert np.allclose(T[:3, 3], c.plan.T_world_part[:3, 3], atol=1e-9)
    cubes = load_blueprint(blueprint_file("stairs"))
    assert len(held_grasps(cubes, "blue_cube", robot.params)) == 2  # centred, either way round


def test_keep_clear_drops_stations_near_other_robots(robot: ReachRobot) -> None:
    bp = load_blueprint(FIXTURES / "one_beam.yaml")
    cands = placement_candidates(bp, "beam", robot)
    s = cands[0].station
    fewer = placement_candidates(bp, "beam", robot, keep_clear=[s[:2]])
    assert len(fewer) < len(cands)
    assert all(math.hypot(c.station[0] - s[0], c.station[1] - s[1]) >= 2 * robot.radius + 0.1 for c in fewer)


def test_a_candidate_whose_approach_crowds_another_robot_goes_last(robot: ReachRobot) -> None:
    """A station clear of another robot's home whose approach pose is not (the robot waiting
    there would block the drive in) is kept but ranked after the candidates whose drive points
    all keep clear (the 42-cube wall's 60 s blocked approaches, session 6)."""
    from youbotsim.motion.planar import backed_off
    from youbotsim.site.reach import PLACE_APPROACH

    bp = load_blueprint(FIXTURES / "one_beam.yaml")
    cands = placement_candidates(bp, "beam", robot)
    first = cands[0]
    clear = 2 * robot.radius + 0.1
    behind = backed_off(first.station, clear + 0.01)  # clear of the station, not of its approach
    approach = first.approach or backed_off(first.station, PLACE_APPROACH)
    assert math.dist(approach[:2], behind[:2]) < clear
    ranked = placement_candidates(bp, "beam", robot, keep_clear=[behind[:2]])
    stations = [c.station for c in ranked]
    assert first.station in stations and stations[0] != first.station
    assert math.hypot(ranked[0].station[0] - behind[0], ranked[0].station[1] - behind[1]) >= clear


@pytest.mark.parametrize("path,na,nd", CASES[:8], ids=lambda v: getattr(v, "stem", str(v)))
def test_every_part_of_the_cases_is_reachable(path: Path, na: int, nd: int, robot: ReachRobot) -> None:
    assert check_reach(load_blueprint(path), robot) == []


UNREACHABLE = """name: high
part_types:
  block:
    model: beam.xml
    size: [0.3, 0.3, 0.6]
    tau: 10.0
    supply: 1
    grip_width: 0.024
parts:
  - {id: block, type: block, position: [0.0, 0.0, 0.3]}
"""


def test_an_unreachable_part_is_named_with_its_reason(robot: ReachRobot, tmp_path: Path) -> None:
    bp = parse_blueprint(UNREACHABLE, "high.yaml")
    problems = check_reach(bp, robot)
    assert [p.part_id for p in problems] == ["block"]
    assert "arm reaches it from no heading" in problems[0].reason
    f = tmp_path / "high.yaml"
    f.write_text(UNREACHABLE)
    out = subprocess.run([sys.executable, "-m", "youbotsim", "validate", "--reach", str(f)],
                         capture_output=True, text=True, env=_env())
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "part 'block'" in lines[0] and "field 'position'" in lines[0]
    ok = subprocess.run([sys.executable, "-m", "youbotsim", "validate", "--reach", str(FIXTURES / "two_squares.yaml")],
                        capture_output=True, text=True, env=_env())
    assert ok.returncode == 0 and "every part reachable" in ok.stdout and "2 build area(s)" in ok.stdout


def _env() -> dict[str, str]:
    import os

    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO / "src") + os.pathsep + env.get("PYTHONPATH", "")
    return env


def test_navigation_map_cells_match_the_plan() -> None:
    """The executor's map puts its cells on the lattice the plan tests: a candidate's station
    is a free cell of the trial's map."""
    from youbotsim.executor.executor import PART_CLEARANCE as EX_CLEARANCE
    from youbotsim.motion.navigation import arena_cost_map
    from youbotsim.physics.scene import build_team_scene
    from youbotsim.trial.deploy import deploy, scene_config
    from youbotsim.skills.params import SkillParams

    assert EX_CLEARANCE == PART_CLEARANCE
    bp = load_blueprint(FIXTURES / "one_beam_45.yaml")
    site = deploy(bp, "one_beam_45.yaml", ["youbot0"], ["youbot1"], SkillParams())
    scene = build_team_scene(bp, scene_config(site, ["youbot0", "youbot1"], None))
    cm = arena_cost_map(scene, resolution=MAP_RESOLUTION, points=site.points())
    assert abs(cm.x_min / MAP_RESOLUTION - round(cm.x_min / MAP_RESOLUTION)) < 1e-9
    r = site.geometry.rects["beam"]
    cm.add_box_obstacle(r.center, r.half, r.yaw, inflate=PART_CLEARANCE)
    for c in placement_candidates(bp, "beam", site.robot, geometry=site.geometry):
        assert not cm.lethal[cm.cell_of(c.station[:2])]
    assert len(scene.build_areas) == 1 and scene.build_areas[0].yaw == pytest.approx(math.pi / 4)


def test_place_at_pose_executes_the_candidate_plan(robot: ReachRobot) -> None:
    """PlaceAtPose given a candidate's plans stands where the plan says."""
    from youbotsim.skills.base import HeldPart, RobotContext
    from youbotsim.skills.place import PlaceAtPose

    bp = load_blueprint(FIXTURES / "cabin_turned.yaml")
    g = held_grasps(bp, "beam", robot.params)[1]
    cands = placement_candidates(bp, "l3_east", robot, T_tool_part=g)
    ctx = RobotContext("r", robot.ik, robot.params, None, None)  # type: ignore[arg-type]
    ctx.held = HeldPart("beam_00/", "beam", g)
    place = PlaceAtPose(ctx, bp.part("l3_east").pose, plans=[cands[0].plan])
    assert place.station == cands[0].station and place.high == cands[0].plan.high


# ---------------------------------------------------------------------------- on the physics
@pytest.mark.slow
@pytest.mark.parametrize("name,na,nd", [("one_beam_45", 1, 1), ("two_squares", 2, 2)])
def test_issue_cases_complete_on_the_physics(name: str, na: int, nd: int, tmp_path: Path) -> None:
    from youbotsim.trial.runner import TrialConfig, run_trial

    rec = run_trial(TrialConfig(str(FIXTURES / f"{name}.yaml"), na, nd, seed=0, max_time=1200.0), tmp_path)
    assert rec["success"], rec["failure"]
    assert all(p["standing"] for p in rec["parts"])


# ---------------------------------------------------------------------------- no endless retries
def test_failed_candidates_are_not_retried_and_the_part_is_given_up() -> None:
    """The executor builds a placement from the ranked candidates for the held grasp; stations
    that failed are left out; when none is left the attempt is given up with its reason (which
    the watchdog's message names) instead of being retried unchanged; a new placement makes
    every station worth trying again."""
    from youbotsim.executor.actions import CandidatePlacement, WaitThenFail
    from youbotsim.executor.executor import TeamExecutor
    from youbotsim.physics.scene import build_team_scene
    from youbotsim.physics.world import World
    from youbotsim.skills.base import HeldPart
    from youbotsim.skills.params import SkillParams
    from youbotsim.team import agents as A
    from youbotsim.trial.deploy import deploy, scene_config
    from youbotsim.trial.record_builder import doing

    bp = load_blueprint(FIXTURES / "one_beam_45.yaml")
    names = ["youbot0", "youbot1"]
    site = deploy(bp, "one_beam_45.yaml", names[:1], names[1:], SkillParams())
    scene = build_team_scene(bp, scene_config(site, names, None))
    world = World(scene, seed=0)
    ex = TeamExecutor(world, bp, A.Team(("youbot0",), ("youbot1",), tuple(scene.cache.center)), site=site)
    ctx = ex.contexts["youbot0"]
    ctx.held = HeldPart("beam_00/", "beam", held_grasps(bp, "beam", SkillParams())[0])
    skill, outcome = ex._start_place("youbot0", A.Place(1, "beam"), 0.0)
    assert isinstance(skill, CandidatePlacement) and outcome is None
    groups = skill.groups
    assert len(groups) >= 2
    first = tuple(tuple(round(float(v), 6) for v in o.station) for o in groups[0][0])
    # the first candidate's navigation failed: the next attempt starts with the second
    ex.failed_candidates[("youbot0", "beam")].append((first, "navigation: no path"))
    skill2, _ = ex._start_place("youbot0", A.Place(2, "beam"), 0.0)
    assert isinstance(skill2, CandidatePlacement) and len(skill2.groups) == len(groups) - 1
    assert skill2.groups[0][0][0].station == groups[1][0][0].station
    # every one failed: given up with the reason, no new placement attempt
    for plans, *_rest in groups:
        ex.failed_candidates[("youbot0", "beam")].append(
            (tuple(tuple(round(float(v), 6) for v in o.station) for o in plans), "navigation: goal in an obstacle"))
    skill3, _ = ex._start_place("youbot0", A.Place(3, "beam"), 0.0)
    assert isinstance(skill3, WaitThenFail) and "gave up" in skill3.why
    assert "beam" in ex.gave_up and "goal in an obstacle" in ex.gave_up["beam"]
    assert "gave up: part beam" in doing(ex)
    # a placement changes the structure: the stations may be tried again
    ex._placing["youbot0"] = ("beam", "")
    ex._end_place("youbot0", A.Place(4, "beam"), A.Outcome(A.Result.OK, False), 1.0)
    assert ex.failed_candidates == {} and "beam" not in ex.gave_up
    # a placement whose every candidate failed with the part in hand: the part is given up
    # with the reason (the agent waits for the structure to change; the watchdog names it)
    ex._placing["youbot0"] = ("beam", "")
    ex.placements.clear()
    ex._end_place("youbot0", A.Place(5, "beam"),
                  A.Outcome(A.Result.BLOCKED, True, "every placement candidate failed: candidate 1: no path"), 2.0)
    assert "no path" in ex.gave_up["beam"] and "gave up: part beam" in doing(ex)


def test_deploy_makes_its_checks_once_per_blueprint_robots_and_parameters(monkeypatch: pytest.MonkeyPatch) -> None:
    """``deploy.checked`` keeps each outcome: the same blueprint (read again from its file),
    robots and assembly parameters are checked once; other parameters or robots are checked
    anew; a refusal is raised again with the same message."""
    from youbotsim.skills.params import SkillParams
    from youbotsim.trial import deploy as D

    calls: list[str] = []
    real = D.check_deployable

    def counted(bp: Any, source: str, robot: Any) -> None:
        calls.append(source)
        real(bp, source, robot)

    monkeypatch.setattr(D, "_CHECKED", {})
    monkeypatch.setattr(D, "check_deployable", counted)
    path = FIXTURES / "one_beam_45.yaml"
    D.checked(load_blueprint(path), "a.yaml", 2, SkillParams())
    D.checked(load_blueprint(path), "a.yaml", 2, SkillParams())
    assert calls == ["a.yaml"]
    D.checked(load_blueprint(path), "a.yaml", 3, SkillParams())
    D.checked(load_blueprint(path), "a.yaml", 2, dataclasses.replace(SkillParams(), place_reach=0.3))
    assert len(calls) == 3

    def refuse(bp: Any, source: str, robot: Any) -> None:
        calls.append(source)
        raise BlueprintError(source, "beam", "position", "cannot be placed: a test's refusal")

    monkeypatch.setattr(D, "check_deployable", refuse)
    for _ in range(2):
        with pytest.raises(BlueprintError, match="b.yaml: part 'beam': field 'position': cannot be placed: a test's refusal"):
            D.checked(load_blueprint(path), "b.yaml", 2, SkillParams())
    assert calls[3:] == ["b.yaml"]
