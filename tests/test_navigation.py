"""Tests of youbotsim.motion.navigation: planner, cost zones, other robots, controllers.

The closed-loop tests drive a kinematic stand-in of the base (a first-order velocity lag,
integrated at 2 ms) through the real localization model, so the controllers see noisy,
delayed 10 Hz fixes exactly as in the physics world.
"""

from __future__ import annotations

import math
import numpy as np
import pytest
from conftest import blueprint_file

from youbotsim.blueprint import Blueprint, Pose, load_blueprint
from youbotsim.errors import ConfigError, PlanningError
from youbotsim.physics.localization import Localization, LocalizationConfig, MarkerTruth
from youbotsim.motion.navigation import (
    ARENA_ZONE_MARGIN,
    ControlStatus,
    CostMap,
    NavGoal,
    Navigator,
    NavObservation,
    Obstacle,
    PlannerParams,
    PrecisionController,
    PrecisionParams,
    Zone,
    arena_cost_map,
    body_to_world_velocity,
    dynamic_costs,
    plan_path,
    saturate_velocity,
    slew_limit,
    world_to_body_velocity,
)
from youbotsim.executor.executor import COST_MAP_MARGIN, PART_CLEARANCE, team_cost_map
from youbotsim.motion.trajectory import BaseLimits
from youbotsim.physics.scene import TeamConfig, TeamScene, build_team_scene

ARM_OFFSET = np.array([0.45, 0.0])  # arm marker in the base frame [m]
DT = 0.002
CONTROL_EVERY = 5  # 100 Hz control


def _map() -> CostMap:
    cm = CostMap((-3.0, 3.0), (-3.0, 3.0), resolution=0.05)
    cm.add_zone(Zone("build_area", (0.0, 0.0), (0.8, 0.8), cost=50.0))
    cm.add_zone(Zone("cache", (2.0, -2.0), (0.5, 0.5), cost=50.0))
    cm.add_box_obstacle((0.0, 0.0), (0.25, 0.25))  # the structure itself
    return cm


def _polyline_points(waypoints, step: float = 0.01) -> np.ndarray:
    pts = []
    w = np.asarray(waypoints, dtype=float)
    for a, b in zip(w[:-1], w[1:]):
        n = max(1, int(np.linalg.norm(b - a) / step))
        pts += [a + (b - a) * k / n for k in range(n + 1)]
    return np.array(pts)


def _in_zone(cm: CostMap, pts: np.ndarray, name: str) -> np.ndarray:
    return np.array([name in cm.zone_at(p) for p in pts])


def test_path_avoids_zone_and_obstacle_when_goal_outside() -> None:
    cm = _map()
    path = plan_path(cm, (-2.0, -2.0), (2.0, 2.0))
    pts = _polyline_points(path.waypoints)
    assert not np.any(_in_zone(cm, pts, "build_area"))
    assert not np.any(_in_zone(cm, pts, "cache"))
    assert 2 <= len(path.waypoints) <= 6
    assert path.waypoints[0] == (-2.0, -2.0) and path.waypoints[-1] == (2.0, 2.0)
    # the straight line would cross the build area; the detour is a bit longer
    assert 4 * math.sqrt(2) < path.length < 4 * math.sqrt(2) + 1.5


def test_goal_inside_zone_is_reached_entering_briefly() -> None:
    cm = _map()
    goal = (0.0, -0.7)  # a station at the build area, south side, outside the structure
    path = plan_path(cm, (-2.5, 2.5), goal)
    pts = _polyline_points(path.waypoints)
    inside = _in_zone(cm, pts, "build_area")
    assert inside[-1]
    # only the final approach is in the zone: it enters once, and late
    enter = int(np.argmax(inside))
    assert np.all(inside[enter:])
    travelled_inside = np.sum(np.linalg.norm(np.diff(pts[enter:], axis=0), axis=1))
    assert travelled_inside < 0.2
    # and the robot centre never comes within its radius of the structure
    for p in pts:
        assert max(abs(p[0]) - 0.25, abs(p[1]) - 0.25, 0.0) >= 0.0
        assert not cm.lethal[cm.cell_of(p)]


def test_other_robots_are_inflated_obstacles() -> None:
    cm = CostMap((-2.0, 2.0), (-2.0, 2.0), resolution=0.05)
    other = Obstacle((0.0, 0.0), 0.35, "youbot1")
    free = plan_path(cm, (-1.5, 0.0), (1.5, 0.0))
    assert len(free.waypoints) == 2  # straight line
    path = plan_path(cm, (-1.5, 0.0), (1.5, 0.0), [other])
    pts = _polyline_points(path.waypoints)
    clearance = np.min(np.linalg.norm(pts - np.array(other.center), axis=1))
    assert clearance >= 0.35 + cm.robot_radius + 0.05 - 1e-9
    with pytest.raises(PlanningError, match="youbot1"):
        plan_path(cm, (-1.5, 0.0), (0.2, 0.0), [other])
    # a start inside another robot's disk escapes it instead of failing
    escape = plan_path(cm, (0.3, 0.0), (1.5, 1.5), [other])
    assert escape.waypoints[-1] == (1.5, 1.5)


def test_two_robots_paths_keep_clear_of_each_other() -> None:
    """Robot B plans around robot A's start and A's path is clear of B's goal."""
    cm = _map()
    a_start, a_goal = (-2.0, 1.5), (2.0, 1.5)
    b_start, b_goal = (0.0, 2.5), (0.0, 1.2)
    # B's goal sits on A's straight route: A treats B's goal pose as where B will be.
    path_a = plan_path(cm, a_start, a_goal, [Obstacle(b_goal, 0.35, "B")])
    path_b = plan_path(cm, b_start, b_goal, [Obstacle(a_start, 0.35, "A")])
    pa = _polyline_points(path_a.waypoints)
    assert np.min(np.linalg.norm(pa - np.array(b_goal), axis=1)) >= 0.75 - 1e-9
    pb = _polyline_points(path_b.waypoints)
    assert np.min(np.linalg.norm(pb - np.array(a_start), axis=1)) >= 0.75 - 1e-9


def test_no_path_is_reported() -> None:
    cm = CostMap((-2.0, 2.0), (-2.0, 2.0), resolution=0.05)
    cm.add_box_obstacle((0.0, 0.0), (0.05, 2.0), inflate=0.1)  # a wall across the arena
    with pytest.raises(PlanningError, match="no path"):
        plan_path(cm, (-1.0, 0.0), (1.0, 0.0))
    with pytest.raises(PlanningError, match="outside"):
        plan_path(cm, (-1.0, 0.0), (5.0, 0.0))


def test_dynamic_costs_do_not_change_static_map() -> None:
    cm = _map()
    before = cm.cost.copy(), cm.lethal.copy()
    cost, lethal = dynamic_costs(cm, [Obstacle((1.0, 1.0))])
    assert lethal.sum() > before[1].sum() and cost.sum() > before[0].sum()
    np.testing.assert_array_equal(cm.cost, before[0])
    np.testing.assert_array_equal(cm.lethal, before[1])


def _dynamic_costs_reference(cm: CostMap, obstacles, params: PlannerParams = PlannerParams()):
    """``dynamic_costs`` as it was written: every disk over the whole map."""
    cost, lethal = cm.cost.copy(), cm.lethal.copy()
    for obs in obstacles:
        d = np.hypot(cm.cx - obs.center[0], cm.cy - obs.center[1])
        r_lethal = obs.radius + cm.robot_radius + params.robot_margin
        lethal |= d <= r_lethal
        ring = (d > r_lethal) & (d <= r_lethal + params.clearance_ring)
        cost[ring] += params.clearance_cost
    return cost, lethal


def test_dynamic_costs_on_disk_boxes_equal_the_whole_map_computation() -> None:
    """Each disk computed on its bounding box gives the grids of the whole-map computation,
    bit for bit: random disks inside, across the edges and corners, off the map, overlapping
    (their rings add), tiny, larger than the map, and on an odd grid."""
    rng = np.random.default_rng(11)
    maps = [_map(), CostMap((-1.03, 2.11), (0.4, 1.77), resolution=0.07, robot_radius=0.3)]
    for case in range(300):
        cm = maps[case % 2]
        x0, y0 = cm.x_min, cm.y_min
        x1, y1 = x0 + cm.nx * cm.resolution, y0 + cm.ny * cm.resolution
        obstacles = []
        for _ in range(int(rng.integers(0, 5))):
            cx = float(rng.uniform(x0 - 1.5, x1 + 1.5))
            cy = float(rng.uniform(y0 - 1.5, y1 + 1.5))
            if rng.random() < 0.3:  # right on an edge or a corner
                cx = float(rng.choice([x0, x1, cx]))
                cy = float(rng.choice([y0, y1, cy]))
            radius = float(rng.choice([0.0, 0.01, rng.uniform(0.0, 1.0), 5.0]))
            obstacles.append(Obstacle((cx, cy), radius))
        params = PlannerParams(robot_margin=float(rng.choice([0.0, 0.05])),
                               clearance_ring=float(rng.choice([0.0, 0.25, 0.6])))
        got = dynamic_costs(cm, obstacles, params)
        want = _dynamic_costs_reference(cm, obstacles, params)
        assert got[0].tobytes() == want[0].tobytes(), case
        assert got[1].tobytes() == want[1].tobytes(), case


def test_velocity_helpers() -> None:
    lim = BaseLimits()
    v = saturate_velocity([3.0, 4.0, 5.0], lim)
    assert math.hypot(v[0], v[1]) == pytest.approx(0.8) and v[2] == pytest.approx(1.6)
    assert v[1] / v[0] == pytest.approx(4.0 / 3.0)
    s = slew_limit([1.0, 0.0, 1.0], [0.0, 0.0, 0.0], 0.1, lim)
    np.testing.assert_allclose(s, [0.125, 0.0, 0.16])
    vb = world_to_body_velocity([1.0, 0.0, 0.3], math.pi / 2)
    np.testing.assert_allclose(vb, [0.0, -1.0, 0.3], atol=1e-12)
    np.testing.assert_allclose(body_to_world_velocity(vb, math.pi / 2), [1.0, 0.0, 0.3],
                               atol=1e-12)


# --- closed loop --------------------------------------------------------------------------


class _KinematicBase:
    """Integrates world-frame velocity commands with a 50 ms first-order lag."""

    def __init__(self, pose) -> None:
        self.x = np.array(pose, dtype=float)
        self.v = np.zeros(3)

    def step(self, cmd: np.ndarray) -> None:
        self.v += (cmd - self.v) * (DT / 0.05)
        self.x += self.v * DT

    def arm_xy(self) -> np.ndarray:
        c, s = math.cos(self.x[2]), math.sin(self.x[2])
        return self.x[:2] + np.array([c * ARM_OFFSET[0] - s * ARM_OFFSET[1],
                                      s * ARM_OFFSET[0] + c * ARM_OFFSET[1]])

    def truth(self) -> MarkerTruth:
        h = 0.5 * self.x[2]
        q = (math.cos(h), 0.0, 0.0, math.sin(h))
        a = self.arm_xy()
        return MarkerTruth(Pose((self.x[0], self.x[1], 0.1), q), Pose((a[0], a[1], 0.35), q))


def _arm_target(base_pose) -> tuple[float, float]:
    c, s = math.cos(base_pose[2]), math.sin(base_pose[2])
    return (base_pose[0] + c * ARM_OFFSET[0] - s * ARM_OFFSET[1],
            base_pose[1] + s * ARM_OFFSET[0] + c * ARM_OFFSET[1])


def _fine_drive(loc: Localization, seconds: float) -> tuple[PrecisionController, "_KinematicBase", float, list]:
    """The precision controller driving a kinematic base from (0.05, -0.08, 0.1) to the origin
    on ``loc``'s fixes until it has arrived and stopped (or ``seconds`` pass); returns the
    controller, the base, the time it first reported arrival (inf: never) and its commands."""
    robot = _KinematicBase((0.05, -0.08, 0.1))
    goal = (0.0, 0.0, 0.0)
    ctl = PrecisionController(_arm_target(goal), goal[2], t_start=0.0)
    t_arrived = math.inf
    cmds = []
    for n in range(int(seconds / DT)):
        t = n * DT
        if loc.due(t):
            loc.sample(t, {"r0": robot.truth()})
        if n % CONTROL_EVERY == 0:
            cmd = ctl.step(t, loc.latest("r0", t))
            cmds.append(cmd)
        robot.step(cmd)
        if ctl.status == ControlStatus.ARRIVED and t_arrived == math.inf:
            t_arrived = t
        if ctl.status == ControlStatus.ARRIVED and np.linalg.norm(robot.v) < 1e-4:
            break
    return ctl, robot, t_arrived, cmds


def test_precision_controller_converges_with_noisy_delayed_fixes() -> None:
    loc = Localization(["r0"], LocalizationConfig(latency_s=0.08), np.random.default_rng(5))
    goal = (0.0, 0.0, 0.0)
    ctl, robot, _, cmds = _fine_drive(loc, 15.0)
    assert all(math.hypot(cmd[0], cmd[1]) <= PrecisionParams().max_speed + 1e-9 for cmd in cmds)
    assert ctl.status == ControlStatus.ARRIVED
    err = np.linalg.norm(robot.arm_xy() - np.array(_arm_target(goal)))
    assert err < 0.004  # tolerance 3 mm on 1 mm-noise fixes
    assert abs(robot.x[2]) < 0.015


def test_precision_controller_arrives_on_fixes_as_noisy_as_its_tolerance() -> None:
    """5 mm fix noise per axis against the 3 mm tolerance: three fixes in a row within it are
    rare (every drive of a trial timed out after 20 s); the mean of the latest MEAN_FIXES,
    from MEAN_AFTER_S on, arrives, with the robot truly within the tolerance. With 1 mm
    noise the single-fix test arrives first (before MEAN_AFTER_S), as before."""
    from youbotsim.motion.navigation.precision import MEAN_AFTER_S

    for noise, seed in ((0.005, 3), (0.005, 4), (0.001, 5)):
        loc = Localization(["r0"], LocalizationConfig(position_noise_m=noise), np.random.default_rng(seed))
        ctl, robot, t_arrived, _ = _fine_drive(loc, 25.0)
        assert ctl.status == ControlStatus.ARRIVED, noise
        assert np.linalg.norm(robot.arm_xy() - np.array(_arm_target((0.0, 0.0, 0.0)))) < 0.004
        assert (t_arrived >= MEAN_AFTER_S) == (noise > 0.002)


def _drive(navs, robots, loc, names, t_end: float, radius: float = 0.35, body: bool = False):
    min_gap = math.inf
    cmds = {n: np.zeros(3) for n in names}
    for k in range(int(t_end / DT)):
        t = k * DT
        if loc.due(t):
            loc.sample(t, {n: robots[n].truth() for n in names})
        if k % CONTROL_EVERY == 0:
            fixes = loc.latest_all(t)
            for n in names:
                others = [Obstacle(tuple(f.base.position[:2]), radius, m)
                          for m, f in fixes.items() if m != n]
                obs = NavObservation(t, fixes.get(n), others)
                if body:  # command in the robot frame; the "wheels" rotate it by the true yaw
                    cmds[n] = body_to_world_velocity(navs[n].step_body(obs), robots[n].x[2])
                else:
                    cmds[n] = navs[n].step(obs)
        for n in names:
            robots[n].step(cmds[n])
        if len(names) == 2:
            a, b = (robots[n].x[:2] for n in names)
            min_gap = min(min_gap, float(np.linalg.norm(a - b)))
        if all(navs[n].status in (ControlStatus.ARRIVED, ControlStatus.FAILED) for n in names):
            break
    return t, min_gap


def test_navigator_reaches_station_at_build_area() -> None:
    cm = _map()
    loc = Localization(["r0"], LocalizationConfig(), np.random.default_rng(11))
    robot = _KinematicBase((-2.0, -2.0, 0.3))
    goal = (0.0, -0.9, math.pi / 2)  # facing the structure from the south
    nav = Navigator(cm, NavGoal(goal, _arm_target(goal)))
    t, _ = _drive({"r0": nav}, {"r0": robot}, loc, ["r0"], 40.0)
    assert nav.status == ControlStatus.ARRIVED, nav.failure
    assert np.linalg.norm(robot.arm_xy() - np.array(_arm_target(goal))) < 0.005
    assert abs(robot.x[2] - goal[2]) < 0.015
    assert nav.path is not None and len(nav.path.waypoints) <= 6
    assert t < 15.0  # ~3.5 m of path at up to 0.8 m/s


def test_body_frame_commands_turning_on_the_way() -> None:
    """step_body rotates with the robot's own yaw estimate while it turns by pi."""
    cm = _map()
    loc = Localization(["r0"], LocalizationConfig(), np.random.default_rng(13))
    robot = _KinematicBase((-2.0, 2.0, -math.pi / 2))
    goal = (-0.9, 0.0, 0.0)  # west station, facing the structure
    nav = Navigator(cm, NavGoal(goal, _arm_target(goal)))
    _drive({"r0": nav}, {"r0": robot}, loc, ["r0"], 40.0, body=True)
    assert nav.status == ControlStatus.ARRIVED, nav.failure
    assert np.linalg.norm(robot.arm_xy() - np.array(_arm_target(goal))) < 0.005


def test_two_navigators_crossing_do_not_collide() -> None:
    cm = CostMap((-3.0, 3.0), (-3.0, 3.0), resolution=0.05)
    names = ["r0", "r1"]
    loc = Localization(names, LocalizationConfig(), np.random.default_rng(12))
    robots = {"r0": _KinematicBase((-2.0, 0.0, 0.0)), "r1": _KinematicBase((0.0, -2.0, 1.57))}
    goals = {"r0": (2.0, 0.0, 0.0), "r1": (0.0, 2.0, 1.57)}
    navs = {n: Navigator(cm, NavGoal(goals[n]), name=n) for n in names}
    _, min_gap = _drive(navs, robots, loc, names, 60.0)
    assert all(navs[n].status == ControlStatus.ARRIVED for n in names), \
        [navs[n].failure for n in names]
    for n in names:
        assert np.linalg.norm(robots[n].x[:2] - np.array(goals[n][:2])) < 0.005
    assert min_gap > 2 * 0.337  # footprint circles never overlapped


@pytest.fixture(scope="module")
def tower() -> Blueprint:
    return load_blueprint(blueprint_file("tower"))


@pytest.fixture(scope="module")
def tower_scene(tower: Blueprint) -> TeamScene:
    return build_team_scene(tower, TeamConfig(n_robots=4))


def _team_map(scene: TeamScene, blueprint: Blueprint, margin: float = COST_MAP_MARGIN) -> CostMap:
    """The map a team navigates on (:func:`youbotsim.executor.executor.team_cost_map`)."""
    return team_cost_map(scene, blueprint, margin=margin)


def test_arena_cost_map_zones_and_keep_out(tower: Blueprint, tower_scene: TeamScene) -> None:
    scene = tower_scene
    cm = _team_map(scene, tower)
    station = scene.cache.of_type("beam")[0].station[:2]
    assert cm.zone_at((0.0, -1.5)) == ["cache"]
    area_half = scene.build_areas[0].half_extents[0]  # the default area: square, at the origin
    assert scene.build_areas[0].center == pytest.approx((0.0, 0.0))
    assert cm.zone_at((0.0, area_half + 0.2)) == ["build_area"]
    assert not cm.lethal[cm.cell_of(station)]  # a cache station is reachable
    assert cm.lethal[cm.cell_of(scene.cache.center)] and cm.lethal[cm.cell_of((0.0, 0.0))]
    # from a start pose north of the build area to a cache station: around, not through
    path = plan_path(cm, scene.start_poses[1][:2], station)
    pts = _polyline_points(path.waypoints)
    half = area_half + ARENA_ZONE_MARGIN
    depth = np.minimum(half - np.abs(pts[:, 0]), half - np.abs(pts[:, 1]))
    assert np.max(depth) < cm.resolution  # at most a corner grazed by a diagonal step
    assert len(path.waypoints) <= 6


def _box_distance(pts: np.ndarray, center, half) -> np.ndarray:
    du = np.maximum(np.abs(pts[:, 0] - center[0]) - half[0], 0.0)
    dv = np.maximum(np.abs(pts[:, 1] - center[1]) - half[1], 0.0)
    return np.hypot(du, dv)


def test_clearance_band_keeps_passing_paths_off_and_lets_goals_in() -> None:
    cm = CostMap((-3.0, 3.0), (-3.0, 3.0), resolution=0.05)
    center, half = (0.0, 0.0), (1.3, 0.1)
    cm.add_zone(Zone("cache", center, (half[0] + 0.3, half[1] + 0.3), cost=50.0))
    cm.add_box_obstacle(center, half, inflate=0.30)  # less than the covering circle
    band = cm.robot_radius + 0.1
    cm.add_clearance_band(center, half, band, 100.0)
    # passing along the long side: the path keeps the band's width once clear of the start
    start, goal = (-1.8, -0.45), (1.8, -0.45)
    pts = _polyline_points(plan_path(cm, start, goal).waypoints)
    far = (np.linalg.norm(pts - start, axis=1) > 0.3) & (np.linalg.norm(pts - goal, axis=1) > 0.3)
    assert np.min(_box_distance(pts[far], center, half)) > band - cm.resolution
    # a station inside the band is reached, coming in from straight out
    station = (0.4, -0.1 - 0.347)
    path = plan_path(cm, (-1.8, -1.5), station)
    assert path.waypoints[-1] == station
    pts = _polyline_points(path.waypoints)
    in_band = pts[_box_distance(pts, center, half) <= band]
    assert np.ptp(in_band[:, 0]) < 2 * cm.resolution
    with pytest.raises(ConfigError):
        cm.add_clearance_band(center, half, -0.1, 1.0)
    with pytest.raises(ConfigError):
        cm.add_clearance_band(center, half, 0.1, math.inf)


def test_arena_cost_map_paths_along_a_cache_row_clear_its_parts(tower: Blueprint) -> None:
    """The team's map (arena_cost_map plus the team's 0.30 m keep-out, PART_CLEARANCE): a
    delivery robot driving from one south-row station to another, or past the row, stays a
    covering circle away from the parts between the two ends."""
    scene = build_team_scene(tower, TeamConfig(n_robots=4, cache_center=(0.0, -2.4)))
    cache, geometry = scene.cache, scene.robot_geometry
    cm = arena_cost_map(scene, margin=COST_MAP_MARGIN)
    cm.add_box_obstacle(cache.center, cache.half_extents, inflate=PART_CLEARANCE)
    south = [s for s in cache.slots if s.index % 2 == 1]
    a, b = south[0].station[:2], south[-1].station[:2]  # the row's west and east ends
    for start, goal in ((a, b), ((a[0] - 0.6, -2.0), (b[0] + 0.8, -3.2))):
        pts = _polyline_points(plan_path(cm, start, goal).waypoints)
        assert np.allclose(pts[-1], goal)
        far = (np.linalg.norm(pts - start, axis=1) > 0.3) & (np.linalg.norm(pts - goal, axis=1) > 0.3)
        d = _box_distance(pts[far], cache.center, cache.half_extents)
        assert np.min(d) > geometry.radius, (start, goal, np.min(d))


def _still_fix(t: float, xy: tuple[float, float]):
    from youbotsim.physics.localization import Fix

    pose = Pose((xy[0], xy[1], 0.0), (1.0, 0.0, 0.0, 0.0))
    return Fix("youbot0", t, t, pose, pose)


def test_a_goal_that_waiting_cannot_change_fails_at_once() -> None:
    """A goal inside a static obstacle is not retried for blocked_timeout: it fails on the
    first step with the planner's reason."""
    cm = _map()
    nav = Navigator(cm, NavGoal((0.0, 0.0, 0.0)), name="youbot0")  # inside the structure
    nav.step(NavObservation(0.0, _still_fix(0.0, (-2.0, -2.0)), [Obstacle((2.0, 2.0), 0.35, "youbot1")]))
    assert nav.status == ControlStatus.FAILED and "lies in an obstacle" in (nav.failure or "")
    assert nav.n_plans == 1


def test_a_goal_blocked_by_a_robot_is_planned_again_only_when_it_moved() -> None:
    cm = _map()
    goal = (-2.0, 2.0, 0.0)
    nav = Navigator(cm, NavGoal(goal), name="youbot0")
    here = (-2.0, 0.5)
    blocker = Obstacle((-2.0, 2.1), 0.35, "youbot1")
    t = 0.0
    for _ in range(50):  # 5 s standing in the goal: one plan only
        nav.step(NavObservation(t, _still_fix(t, here), [blocker]))
        t += 0.1
    assert nav.status == ControlStatus.WAITING and "blocked by youbot1" in (nav.failure or "")
    assert nav.n_plans == 1
    moved = Obstacle((-0.8, 2.6), 0.35, "youbot1")  # it left: planned again, on the way
    for _ in range(20):
        nav.step(NavObservation(t, _still_fix(t, here), [moved]))
        t += 0.1
    assert nav.n_plans == 2 and nav.status == ControlStatus.TRACKING


def _astar_reference(step_cost, passable, start, goal, h):
    """The planner's A* written plainly (dicts, a set, a loop over the moves): the search
    ``planner._astar`` must reproduce expansion for expansion."""
    import heapq

    nx, ny = passable.shape
    res = 0.05
    moves = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
             (-1, -1, math.sqrt(2.0)), (-1, 1, math.sqrt(2.0)), (1, -1, math.sqrt(2.0)), (1, 1, math.sqrt(2.0))]
    g_cost, parent, closed = {start: 0.0}, {start: None}, set()
    heap = [(h[start], 0.0, start[0] * ny + start[1], start)]
    expansions = 0
    while heap:
        _, g, _, c = heapq.heappop(heap)
        if c in closed:
            continue
        closed.add(c)
        if c == goal:
            break
        expansions += 1
        i, j = c
        for di, dj, step in moves:
            n = (i + di, j + dj)
            if not (0 <= n[0] < nx and 0 <= n[1] < ny) or not passable[n] or n in closed:
                continue
            if di and dj and not (passable[i, j + dj] and passable[i + di, j]):
                continue
            ng = g + step * res * 0.5 * (step_cost[c] + step_cost[n])
            if ng < g_cost.get(n, math.inf):
                g_cost[n], parent[n] = ng, c
                heapq.heappush(heap, (ng + h[n], ng, n[0] * ny + n[1], n))
    if goal not in closed:
        return None, math.inf, expansions
    chain, c = [], goal
    while c is not None:
        chain.append(c)
        c = parent[c]
    return chain[::-1], g_cost[goal], expansions


def _random_map(rng: np.random.Generator, zone: bool, blocked: float) -> tuple[CostMap, np.ndarray, np.ndarray]:
    """A 3 m x 3 m map (with a costly zone if ``zone``), random extra costs on a fifth of its
    cells and ``blocked`` of them made lethal: (map, step costs, passable cells)."""
    cm = CostMap((-1.5, 1.5), (-1.5, 1.5), resolution=0.05)
    if zone:
        cm.add_zone(Zone("z", (0.3, -0.2), (0.4, 0.3), cost=30.0))
    cost = cm.cost + (rng.random(cm.shape) < 0.2) * rng.integers(0, 20, cm.shape)
    passable = ~(cm.lethal | (rng.random(cm.shape) < blocked))
    return cm, cost, passable


def test_astar_is_the_plain_search_expansion_for_expansion() -> None:
    """The flat-list A* of the planner finds the same cells, cost and number of expansions as
    the plain search on random maps (obstacles, costly cells, a zone; weighted heuristic)."""
    from youbotsim.motion.navigation import planner

    rng = np.random.default_rng(3)
    for case in range(40):
        cm, cost, passable = _random_map(rng, zone=bool(case % 2), blocked=0.25)
        free = np.argwhere(passable)
        start, goal = (tuple(int(v) for v in free[rng.integers(len(free))]) for _ in range(2))
        window = (slice(0, cm.nx), slice(0, cm.ny))
        goal_xy = cm.center_of(goal)
        weight = 1.5 if case % 3 else 1.0
        h = weight * planner._heuristic(cm, goal, goal_xy, cost, passable, window)  # noqa: SLF001
        want = _astar_reference(cost, passable, start, goal, h)
        got = planner._astar(cm, cost, passable, start, goal, goal_xy, window, 10**6, weight)  # noqa: SLF001
        assert got[0] == want[0] and got[1] == want[1] and got[2] == want[2], case


def test_astar_in_a_window_and_from_a_blocked_start_is_the_plain_search() -> None:
    """In a window of the map (its border acts as a wall), and from a start or towards a goal
    inside an obstacle, the planner's A* is still the plain search on the window's cells."""
    from youbotsim.motion.navigation import planner

    rng = np.random.default_rng(4)
    for case in range(80):
        cm, cost, passable = _random_map(rng, zone=bool(case % 2), blocked=0.2)
        i0, j0 = (int(v) for v in rng.integers(0, 20, 2))
        i1, j1 = (int(v) for v in rng.integers(35, cm.nx + 1, 2))
        window = (slice(i0, i1), slice(j0, j1))
        free, walls = np.argwhere(passable[window]), np.argwhere(~passable[window])
        # a quarter of the starts and a tenth of the goals inside an obstacle
        start, goal = (tuple(int(v) + o for v, o in zip(c[rng.integers(len(c))], (i0, j0)))
                       for c in (walls if case % 4 == 0 else free, walls if case % 10 == 5 else free))
        goal_xy = cm.center_of(goal)
        weight = 1.5 if case % 3 else 1.0
        h = weight * planner._heuristic(cm, goal, goal_xy, cost, passable, window)  # noqa: SLF001
        want = _astar_reference(cost[window], passable[window], (start[0] - i0, start[1] - j0),
                                (goal[0] - i0, goal[1] - j0), h)
        got = planner._astar(cm, cost, passable, start, goal, goal_xy, window, 10**6, weight)  # noqa: SLF001
        want_cells = None if want[0] is None else [(a + i0, b + j0) for a, b in want[0]]
        assert got[0] == want_cells and got[1] == want[1] and got[2] == want[2], case


def _simplify_reference(cm: CostMap, points, cost, lethal):
    """``simplify_path`` as it was written: numpy on one candidate segment at a time."""

    def samples(a, b):
        n = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / (0.25 * cm.resolution))))
        s = np.arange(n + 1) * (1.0 / n)
        r = cm.resolution
        i = ((a[0] - cm.x_min) / r + ((b[0] - a[0]) / r) * s).astype(np.intp)
        j = ((a[1] - cm.y_min) / r + ((b[1] - a[1]) / r) * s).astype(np.intp)
        return np.clip(i, 0, cm.nx - 1), np.clip(j, 0, cm.ny - 1)

    def seg_cost(a, b):
        si, sj = samples(a, b)
        c = cost[si, sj]
        length = float(np.linalg.norm(b - a))
        return float(0.5 * (c[:-1] + c[1:]).sum()) * length / (c.size - 1)

    dense = np.array([np.asarray(p, dtype=float)[:2] for p in points])
    if len(dense) <= 2:
        return list(dense)
    ci = np.clip(np.floor((dense[:, 0] - cm.x_min) / cm.resolution).astype(int), 0, cm.nx - 1)
    cj = np.clip(np.floor((dense[:, 1] - cm.y_min) / cm.resolution).astype(int), 0, cm.ny - 1)
    c = cost[ci, cj]
    steps = np.linalg.norm(np.diff(dense, axis=0), axis=1) * 0.5 * (c[:-1] + c[1:])
    cum_dense = np.concatenate([[0.0], np.cumsum(steps)])
    d = np.diff(dense, axis=0)
    keep = [0]
    for k in range(1, len(dense) - 1):
        cross = d[k - 1, 0] * d[k, 1] - d[k - 1, 1] * d[k, 0]
        if abs(cross) > 1e-12 or float(d[k - 1] @ d[k]) <= 0.0:
            keep.append(k)
    keep.append(len(dense) - 1)
    pts = [dense[k] for k in keep]
    cells = [(int(ci[k]), int(cj[k])) for k in keep]
    cum = cum_dense[keep]
    out, i = [pts[0]], 0
    while i < len(pts) - 1:
        best = i + 1
        for j in range(len(pts) - 1, i + 1, -1):
            si, sj = samples(pts[i], pts[j])
            bad = lethal[si, sj]
            if np.any(bad):
                ends = ((si == cells[i][0]) & (sj == cells[i][1])) | ((si == cells[j][0]) & (sj == cells[j][1]))
                if np.any(bad & ~ends):
                    continue
            if seg_cost(pts[i], pts[j]) > (cum[j] - cum[i]) * (1 + 1e-6) + 0.25 * cm.resolution:
                continue
            best = j
            break
        out.append(pts[best])
        i = best
    return out


def test_simplify_path_gives_the_waypoints_of_the_segment_by_segment_search() -> None:
    """The shortcuts tried all at once from each kept point give the waypoints of the plain
    segment-by-segment search, bit for bit: A* paths on random maps (walls, costly cells, a
    zone) from and to random points of their cells, and random walks with turns back, repeated
    points and points off the map; as a list of points or as one array."""
    from youbotsim.motion.navigation import planner

    rng = np.random.default_rng(5)
    for case in range(60):
        cm = CostMap((-1.5, 1.5), (-1.5, 1.5), resolution=0.05)
        cm.add_zone(Zone("z", (0.3, -0.2), (0.4, 0.3), cost=30.0))
        cost = cm.cost + (rng.random(cm.shape) < 0.1) * rng.integers(0, 60, cm.shape)
        lethal = cm.lethal | (rng.random(cm.shape) < float(rng.choice([0.0, 0.05, 0.2])))
        if case % 3:
            free = np.argwhere(~lethal)
            start, goal = (tuple(int(v) for v in free[rng.integers(len(free))]) for _ in range(2))
            window = (slice(0, cm.nx), slice(0, cm.ny))
            chain = planner._astar(cm, cost, ~lethal, start, goal, cm.center_of(goal), window,  # noqa: SLF001
                                   10**6, 1.5)[0]
            if chain is None:
                continue
            jitter = lambda c: cm.center_of(c) + rng.uniform(-0.025, 0.025, 2)  # noqa: E731
            points = [jitter(chain[0])] + [cm.center_of(c) for c in chain[1:-1]] + [jitter(chain[-1])]
        else:
            steps = rng.choice([-0.05, 0.0, 0.05], size=(int(rng.integers(1, 60)), 2))
            points = list(rng.uniform(-1.8, 1.8, 2) + np.concatenate([[[0.0, 0.0]], np.cumsum(steps, axis=0)]))
        want = _simplify_reference(cm, points, cost, lethal)
        for given in (points, np.array(points)):
            got = planner.simplify_path(cm, given, cost, lethal)
            assert [p.tolist() for p in got] == [p.tolist() for p in want], case


def _slew_reference(v_new, v_old, dt, limits, factor=1.0):
    """``slew_limit`` as it was written on numpy arrays."""
    v = np.array(v_new, dtype=float)
    old = np.asarray(v_old, dtype=float)
    if dt <= 0.0:
        return old.copy()
    dv = v[:2] - old[:2]
    max_dv = limits.max_linear_acceleration * factor * dt
    n = math.hypot(dv[0], dv[1])
    if n > max_dv:
        v[:2] = old[:2] + dv * (max_dv / n)
    max_dw = limits.max_angular_acceleration * factor * dt
    v[2] = old[2] + min(max(v[2] - old[2], -max_dw), max_dw)
    return v


def test_velocity_helpers_give_the_bits_of_their_numpy_forms() -> None:
    """Saturation, slew limit and the frame rotation work on floats now: the same operations
    in the same order, so bit for bit what the numpy versions gave (a trial's record depends
    on it)."""
    limits = BaseLimits()
    rng = np.random.default_rng(9)
    for _ in range(2000):
        v, old = rng.normal(0.0, 0.6, 3), rng.normal(0.0, 0.6, 3)
        dt = float(rng.choice([0.0, 0.02, 0.004, 0.1]))
        assert slew_limit(v, old, dt, limits, 1.5).tolist() == _slew_reference(v, old, dt, limits, 1.5).tolist()
        w = np.array(v, dtype=float)
        speed = math.hypot(w[0], w[1])
        if speed > limits.max_linear_velocity:
            w[:2] *= limits.max_linear_velocity / speed
        w[2] = min(max(w[2], -limits.max_angular_velocity), limits.max_angular_velocity)
        assert saturate_velocity(v, limits).tolist() == w.tolist()
        yaw = float(rng.uniform(-math.pi, math.pi))
        c, s = math.cos(yaw), math.sin(yaw)
        assert world_to_body_velocity(v, yaw).tolist() == [c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]]


def test_float_controller_arithmetic_matches_the_array_forms_bit_for_bit() -> None:
    """The controllers' per-period ``*3`` functions on floats give exactly the bits of the
    array computations they replaced (numpy's elementwise IEEE operations)."""
    from youbotsim.motion.navigation.velocity import saturate3, slew3, world_to_body3

    rng = np.random.default_rng(7)
    lim = BaseLimits()
    for _ in range(2000):
        v = rng.normal(0.0, 0.6, 3)
        old = rng.normal(0.0, 0.6, 3)
        yaw, dt, factor = float(rng.uniform(-4, 4)), float(rng.choice([0.0, 0.02, 0.5])), 1.5
        # world -> body, as an array expression
        c, s = math.cos(yaw), math.sin(yaw)
        ref = np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])
        assert np.array_equal(np.array(world_to_body3(*v.tolist(), yaw)), ref)
        # saturation
        speed = math.hypot(v[0], v[1])  # as the array forms did
        ref = v.copy()
        if speed > lim.max_linear_velocity:
            ref[:2] *= lim.max_linear_velocity / speed
        ref[2] = np.clip(ref[2], -lim.max_angular_velocity, lim.max_angular_velocity)
        assert np.array_equal(np.array(saturate3(*v.tolist(), lim)), ref)
        # slew limit
        ref = v.copy()
        if dt > 0.0:
            d = v[:2] - old[:2]
            max_dv = lim.max_linear_acceleration * factor * dt
            n = math.hypot(d[0], d[1])
            if n > max_dv:
                ref[:2] = old[:2] + d * (max_dv / n)
            max_dw = lim.max_angular_acceleration * factor * dt
            ref[2] = old[2] + np.clip(v[2] - old[2], -max_dw, max_dw)
        else:
            ref = old.copy()
        got = slew3(*v.tolist(), tuple(old.tolist()), dt, lim, factor)
        assert np.array_equal(np.array(got), ref)


def test_a_straight_goal_drives_the_line_the_grid_path_leaves() -> None:
    """A short drive from outside the build area into it: on the grid the path keeps out of
    the zone as long as it can and enters late (here 0.17 m off the line); with
    ``NavGoal(straight=True)`` it is the straight line (free of lethal cells), and the base
    keeps to it."""
    cm = _map()
    start, goal = (-0.82, -0.667, 0.1), (-0.621, -0.647, 0.1)
    line = np.array(goal[:2]) - np.array(start[:2])

    def off(p) -> float:
        d = np.asarray(p, dtype=float)[:2] - np.array(start[:2])
        return abs(float(d[0] * line[1] - d[1] * line[0])) / float(np.linalg.norm(line))

    assert max(off(p) for p in plan_path(cm, start[:2], goal[:2]).waypoints) > 0.1
    loc = Localization(["r0"], LocalizationConfig(), np.random.default_rng(17))
    robot = _KinematicBase(start)
    nav = Navigator(cm, NavGoal(goal, _arm_target(goal), straight=True))
    worst = 0.0
    cmd = np.zeros(3)
    for k in range(int(20.0 / DT)):
        t = k * DT
        if loc.due(t):
            loc.sample(t, {"r0": robot.truth()})
        if k % CONTROL_EVERY == 0:
            cmd = nav.step(NavObservation(t, loc.latest("r0", t)))
        robot.step(cmd)
        worst = max(worst, off(robot.x))
        if nav.status in (ControlStatus.ARRIVED, ControlStatus.FAILED):
            break
    assert nav.status == ControlStatus.ARRIVED, nav.failure
    assert nav.path is not None and len(nav.path.waypoints) == 2
    assert worst < 0.003


def test_the_cost_map_s_shapes_computed_on_their_cells_are_the_whole_map_computation():
    """CostMap computes each zone, band and obstacle on the cells around it only (a site
    190 m across has 15 million cells): the grids are those of the whole-map computation
    (the formulas as they were), cell for cell, for random shapes, turned, at the border and
    partly outside."""
    from youbotsim.motion.navigation.costmap import CostMap, Zone

    rng = np.random.default_rng(7)
    cm = CostMap((-3.0, 4.2), (-2.5, 3.1), resolution=0.05, robot_radius=0.35)
    cx, cy = np.meshgrid(cm.xs, cm.ys, indexing="ij")
    assert np.array_equal(cm.cx, cx) and np.array_equal(cm.cy, cy)
    cost = np.ones(cm.shape)
    r = cm.robot_radius
    lethal = (cx < cm.x_min + r) | (cx > cm.x_min + cm.nx * 0.05 - r) | (cy < cm.y_min + r) | \
        (cy > cm.y_min + cm.ny * 0.05 - r)
    assert np.array_equal(cm.lethal, lethal)

    def local(center, yaw):
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = cx - center[0], cy - center[1]
        return c * dx + s * dy, -s * dx + c * dy

    for k in range(60):
        center = tuple(rng.uniform((-4.0, -3.5), (5.0, 4.0)))
        half = tuple(rng.uniform(0.01, 1.2, 2))
        yaw = float(rng.uniform(-math.pi, math.pi))
        what = k % 4
        if what == 0:
            cm.add_zone(Zone("z", center, half, yaw, cost=float(rng.uniform(1, 60))))
            u, v = local(center, yaw)
            cost[(np.abs(u) <= half[0]) & (np.abs(v) <= half[1])] += cm.zones[-1].cost
        elif what == 1:
            width, c = float(rng.uniform(0, 0.5)), float(rng.uniform(1, 100))
            cm.add_clearance_band(center, half, width, c, yaw)
            u, v = local(center, yaw)
            cost[(np.abs(u) <= half[0] + width) & (np.abs(v) <= half[1] + width)] += c
        elif what == 2:
            grow = float(rng.uniform(0, 0.4))
            cm.add_box_obstacle(center, half, yaw, inflate=grow)
            u, v = local(center, yaw)
            lethal |= np.hypot(np.maximum(np.abs(u) - half[0], 0.0), np.maximum(np.abs(v) - half[1], 0.0)) <= grow
        else:
            radius = float(rng.uniform(0.01, 0.8))
            cm.add_disk_obstacle(center, radius)
            lethal |= np.hypot(cx - center[0], cy - center[1]) <= radius + r
        assert np.array_equal(cm.cost, cost) and np.array_equal(cm.lethal, lethal), k
    assert lethal.any() and (cost > 1).any() and not lethal.all()
