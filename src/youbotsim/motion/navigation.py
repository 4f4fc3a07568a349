"""Navigation of the holonomic base (paper §VI-A): a grid-based global planner over a static
cost map, a trajectory tracker, and the near-goal proportional controller on the arm fix.

Pieces, from the bottom up:

- :class:`CostMap`: a static 2-D grid over the arena for the *robot centre*. Cells carry a
  traversal cost (1 = free floor); zones such as the part cache and the build area add a high
  cost so that robots cross them only when their goal lies inside; clearance bands
  (:meth:`CostMap.add_clearance_band`) add cost near an obstacle kept out by less than the
  robot's radius; obstacles (inflated by the robot's radius) and the arena border are lethal.
- :func:`team_cost_map`: that map for the team scene (cache and build area as zones, their
  footprints lethal).
- :func:`plan_path`: 8-connected A* from start to goal on the cost map with other robots as
  inflated lethal disks (with a soft clearance ring), followed by cost-aware line-of-sight
  simplification into a few waypoints (:func:`simplify_path`). The heuristic adds the
  unavoidable cost of the goal's zone and is weighted (1.5 by default: paths cost at most
  1.5x the optimum, in practice the same) so a plan takes a few ms. A start inside an
  obstacle may escape it; a goal inside one is an error.
- :class:`TrajectoryTracker`: follows a :class:`~youbotsim.motion.trajectory.BaseTrajectory` with
  velocity feed-forward plus proportional feedback on the base fix. Because a fix is old when
  it arrives, the error is taken against the reference *at the fix's capture time*.
- :class:`PrecisionController`: the paper's second controller, "simple proportional feedback
  control on the base velocity given the position of the arm": it drives the arm marker's
  horizontal position to a target and the base yaw to a target, saturated to the base limits,
  and declares arrival once several consecutive fixes are within tolerance.
- :class:`Navigator`: a non-blocking state machine that plans, tracks, brakes and waits when
  its trajectory would come too close to another robot within a time horizon (others
  predicted at their estimated velocity), replans under a right-of-way rule, and hands over
  to the precision controller near the goal. Known limit: two robots whose goals each lie
  where the other waits (a head-on swap) wait until ``blocked_timeout`` and fail; no robot
  steps aside.

**Velocity commands**: ``step`` methods return the **world frame** ``(vx [m/s], vy [m/s],
wz [rad/s])``; ``step_body`` methods return the same command in the **robot's own frame**,
which is what ``world.RobotCommand.base_velocity`` takes. The rotation uses the robot's own
yaw estimate (latest fix dead-reckoned with its commanded yaw rate, :func:`body_command`),
never the true yaw, so a heading error turns into a small path error as on the real robot.

Nothing here reads ``MjData``: controllers see fixes (:class:`~youbotsim.physics.localization.Fix`),
the time, and other robots' poses as the agent knows them.
"""

from __future__ import annotations

import enum
import heapq
import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from youbotsim.errors import ConfigError, PlanningError
from youbotsim.physics.localization import Fix, extrapolate_planar
from youbotsim.motion.trajectory import (
    BaseLimits,
    BaseTrajectory,
    plan_base_trajectory,
    unwrap_yaw,
    wrap_angle,
)

FloatArray = NDArray[np.float64]

#: Default radius of a circle that covers a youBot footprint (0.570 x 0.360 m: half-diagonal
#: 0.337 m) with the arm tucked [m].
ROBOT_RADIUS = 0.35

_SQRT2 = math.sqrt(2.0)


def world_to_body_velocity(v_world: ArrayLike, yaw: float) -> FloatArray:
    """Rotate a world-frame planar velocity (vx, vy, wz) into the base frame of heading ``yaw``."""
    v = np.asarray(v_world, dtype=float)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])


def body_to_world_velocity(v_body: ArrayLike, yaw: float) -> FloatArray:
    """Rotate a base-frame planar velocity (vx, vy, wz) into the world frame."""
    v = np.asarray(v_body, dtype=float)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def saturate_velocity(v_world: ArrayLike, limits: BaseLimits) -> FloatArray:
    """Scale the linear part down to ``max_linear_velocity`` (keeping its direction) and clip
    the yaw rate to ``max_angular_velocity``."""
    v = np.array(v_world, dtype=float)
    speed = math.hypot(v[0], v[1])
    if speed > limits.max_linear_velocity:
        v[:2] *= limits.max_linear_velocity / speed
    v[2] = min(max(v[2], -limits.max_angular_velocity), limits.max_angular_velocity)
    return v


def slew_limit(
    v_new: ArrayLike, v_old: ArrayLike, dt: float, limits: BaseLimits, factor: float = 1.0
) -> FloatArray:
    """Limit the change of a velocity command over ``dt`` [s] to the base accelerations
    (times ``factor``): linear change by norm, yaw-rate change by magnitude."""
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


# --- cost map -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Zone:
    """A rectangular high-cost region of the map (for the robot centre).

    Attributes:
        name: e.g. ``"cache"`` or ``"build_area"``.
        center: (x, y) [m] in the world frame.
        half_extents: half sizes (x, y) along the zone's own axes [m].
        yaw: rotation of the zone about vertical [rad].
        cost: extra cost per metre travelled inside (added to the free-floor cost of 1).
    """

    name: str
    center: tuple[float, float]
    half_extents: tuple[float, float]
    yaw: float = 0.0
    cost: float = 50.0


@dataclass(frozen=True)
class Obstacle:
    """A disk that the robot centre must keep out of, e.g. another robot.

    Attributes:
        center: (x, y) [m] in the world frame.
        radius: radius of the obstacle itself [m]; the planner adds the robot's own radius and
            a margin.
        name: what it is (for error messages).
    """

    center: tuple[float, float]
    radius: float = ROBOT_RADIUS
    name: str = "obstacle"
    priority: float = 0.0  #: right of way: a navigator yields to higher (ties: smaller name)
    stamp: float | None = None  #: time the position is of [s] (for velocity estimates)
    velocity: tuple[float, float] | None = None  #: known velocity [m/s]; else estimated


def obstacles_from_fixes(
    fixes: Sequence[Fix], radius: float = ROBOT_RADIUS, priority: float = 0.0
) -> list[Obstacle]:
    """Other robots as disk obstacles at their localized base positions."""
    return [
        Obstacle((fix.base.position[0], fix.base.position[1]), radius, fix.robot, priority,
                 stamp=fix.stamp)
        for fix in fixes
    ]


class CostMap:
    """A static cost grid over the arena for the robot centre.

    Cell ``(i, j)`` covers ``x in [x_min + i r, x_min + (i + 1) r)`` and likewise in y, with
    ``r`` = ``resolution``; its centre is the point the planner uses.

    Args:
        x_range, y_range: arena extent (min, max) [m] in the world frame.
        resolution: cell size [m].
        robot_radius: radius of the robot's covering circle [m]; static obstacles and the
            arena border are inflated by it.
    """

    def __init__(
        self,
        x_range: tuple[float, float],
        y_range: tuple[float, float],
        resolution: float = 0.05,
        robot_radius: float = ROBOT_RADIUS,
    ) -> None:
        if not resolution > 0.0:
            raise ConfigError("CostMap", "resolution", f"must be > 0, got {resolution!r}")
        if not (x_range[1] > x_range[0] and y_range[1] > y_range[0]):
            raise ConfigError("CostMap", "x_range/y_range", f"empty arena {x_range} x {y_range}")
        self.resolution = float(resolution)
        self.robot_radius = float(robot_radius)
        self.x_min, self.y_min = float(x_range[0]), float(y_range[0])
        self.nx = int(math.ceil((x_range[1] - x_range[0]) / resolution))
        self.ny = int(math.ceil((y_range[1] - y_range[0]) / resolution))
        xs = self.x_min + (np.arange(self.nx) + 0.5) * resolution
        ys = self.y_min + (np.arange(self.ny) + 0.5) * resolution
        #: centre coordinates of every cell, shape (nx, ny)
        self.cx, self.cy = np.meshgrid(xs, ys, indexing="ij")
        #: traversal cost per metre of each cell (1 = free floor)
        self.cost = np.ones((self.nx, self.ny))
        #: cells the robot centre may never occupy
        self.lethal = np.zeros((self.nx, self.ny), dtype=bool)
        self.zones: list[Zone] = []
        r = self.robot_radius
        x_max = self.x_min + self.nx * resolution
        y_max = self.y_min + self.ny * resolution
        self.lethal |= (self.cx < self.x_min + r) | (self.cx > x_max - r)
        self.lethal |= (self.cy < self.y_min + r) | (self.cy > y_max - r)

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape (nx, ny)."""
        return (self.nx, self.ny)

    def _local(self, center: Sequence[float], yaw: float) -> tuple[FloatArray, FloatArray]:
        c, s = math.cos(yaw), math.sin(yaw)
        dx = self.cx - center[0]
        dy = self.cy - center[1]
        return c * dx + s * dy, -s * dx + c * dy

    def add_zone(self, zone: Zone) -> None:
        """Add a high-cost zone (costs add where zones overlap)."""
        if not (zone.cost >= 0.0 and math.isfinite(zone.cost)):
            raise ConfigError("CostMap.add_zone", zone.name, f"cost must be >= 0, got {zone.cost}")
        u, v = self._local(zone.center, zone.yaw)
        inside = (np.abs(u) <= zone.half_extents[0]) & (np.abs(v) <= zone.half_extents[1])
        self.cost[inside] += zone.cost
        self.zones.append(zone)

    def add_box_obstacle(
        self, center: Sequence[float], half_extents: Sequence[float], yaw: float = 0.0,
        inflate: float | None = None,
    ) -> None:
        """Mark a rectangle, grown by ``inflate`` [m] (default: the robot radius), as lethal."""
        grow = self.robot_radius if inflate is None else float(inflate)
        u, v = self._local(center, yaw)
        du = np.maximum(np.abs(u) - half_extents[0], 0.0)
        dv = np.maximum(np.abs(v) - half_extents[1], 0.0)
        self.lethal |= np.hypot(du, dv) <= grow

    def add_clearance_band(
        self, center: Sequence[float], half_extents: Sequence[float], width: float,
        cost: float, yaw: float = 0.0,
    ) -> None:
        """Add ``cost`` per metre to every cell of a rectangle grown by ``width`` [m] on each
        side (square corners).

        A soft margin around an obstacle whose lethal inflation is smaller than the robot's
        covering circle (a pick station faces its part closer than the circle allows): the
        planner then keeps paths that merely pass the obstacle at least ``width`` away, while
        a goal inside the band is still reached, by its shortest way in. Square rather than
        rounded corners: a path rounds the band with one waypoint per corner (every waypoint
        is a stop of the base trajectory), not with a waypoint per cell of an arc.
        """
        if not (cost >= 0.0 and math.isfinite(cost)):
            raise ConfigError("CostMap.add_clearance_band", "cost", f"must be >= 0, got {cost}")
        if not (width >= 0.0 and math.isfinite(width)):
            raise ConfigError("CostMap.add_clearance_band", "width", f"must be >= 0, got {width}")
        u, v = self._local(center, yaw)
        inside = (np.abs(u) <= half_extents[0] + width) & (np.abs(v) <= half_extents[1] + width)
        self.cost[inside] += cost

    def add_disk_obstacle(
        self, center: Sequence[float], radius: float, inflate: float | None = None
    ) -> None:
        """Mark a disk, grown by ``inflate`` [m] (default: the robot radius), as lethal."""
        grow = self.robot_radius if inflate is None else float(inflate)
        self.lethal |= np.hypot(self.cx - center[0], self.cy - center[1]) <= radius + grow

    def cell_of(self, xy: Sequence[float]) -> tuple[int, int]:
        """The cell containing point ``xy`` [m].

        Raises:
            PlanningError: the point is outside the map.
        """
        i = int(math.floor((xy[0] - self.x_min) / self.resolution))
        j = int(math.floor((xy[1] - self.y_min) / self.resolution))
        if not (0 <= i < self.nx and 0 <= j < self.ny):
            raise PlanningError(f"point ({xy[0]:.3f}, {xy[1]:.3f}) m is outside the cost map")
        return i, j

    def center_of(self, cell: tuple[int, int]) -> FloatArray:
        """Centre (x, y) [m] of a cell."""
        return np.array([self.cx[cell], self.cy[cell]])

    def zone_at(self, xy: Sequence[float]) -> list[str]:
        """Names of the zones containing point ``xy``."""
        out = []
        for zone in self.zones:
            c, s = math.cos(zone.yaw), math.sin(zone.yaw)
            dx, dy = xy[0] - zone.center[0], xy[1] - zone.center[1]
            if abs(c * dx + s * dy) <= zone.half_extents[0] and \
                    abs(-s * dx + c * dy) <= zone.half_extents[1]:
                out.append(zone.name)
        return out


def team_cost_map(
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    build_center: Sequence[float],
    build_half_extents: Sequence[float],
    cache_center: Sequence[float],
    cache_half_extents: Sequence[float],
    *,
    resolution: float = 0.05,
    robot_radius: float = ROBOT_RADIUS,
    zone_margin: float = 0.5,
    zone_cost: float = 50.0,
    keep_out: float = 0.2,
) -> CostMap:
    """The static map of the team scene (paper §VI-A): high cost at the cache and the build
    area, so robots approach them only when they need to.

    Args:
        x_range, y_range: arena extent [m].
        build_center, build_half_extents: the build area (structure footprint) [m].
        cache_center, cache_half_extents: the cache island's footprint [m].
        resolution: cell size [m].
        robot_radius: radius of the robot's covering circle [m] (arena border inflation).
        zone_margin: the high-cost zones extend this far beyond each footprint [m], so the
            stations at which robots work there lie inside them.
        zone_cost: extra cost per metre inside a zone.
        keep_out: the footprints themselves, grown by this [m], are lethal for the robot
            centre. Less than ``robot_radius``: a station faces its slot with the base front
            (0.285 m ahead of the centre) a few cm from the parts, which the covering circle
            would forbid; the zone cost keeps paths from skirting the footprints otherwise.
    """
    cm = CostMap(x_range, y_range, resolution, robot_radius)
    for name, c, h in (("build_area", build_center, build_half_extents),
                       ("cache", cache_center, cache_half_extents)):
        cm.add_zone(Zone(name, (float(c[0]), float(c[1])),
                         (float(h[0]) + zone_margin, float(h[1]) + zone_margin), cost=zone_cost))
        cm.add_box_obstacle(c, h, inflate=keep_out)
    return cm


# --- planner ------------------------------------------------------------------------------


@dataclass(frozen=True)
class PlannerParams:
    """Parameters of the global planner.

    Attributes:
        robot_margin: extra clearance kept from other robots' disks [m], on top of both radii.
        clearance_ring: width of a soft-cost ring around each other robot's lethal disk [m].
        clearance_cost: extra cost per metre inside that ring.
        escape_cost: cost per metre of lethal cells when the start lies inside an obstacle, so
            the robot can leave it by the shortest way.
        max_expansions: cap on A* expansions (a planning error beyond it).
        heuristic_weight: weight of the A* heuristic; above 1 trades optimality (the path
            costs at most that factor more) for far fewer expansions.
        window_margin: A* first searches the bounding box of start and goal grown by this
            [m], and the whole map only if that finds no path.
    """

    robot_margin: float = 0.05
    clearance_ring: float = 0.25
    clearance_cost: float = 5.0
    escape_cost: float = 200.0
    max_expansions: int = 400_000
    window_margin: float = 1.5
    heuristic_weight: float = 1.5


@dataclass(frozen=True)
class Path:
    """A planned path of the robot centre.

    Attributes:
        waypoints: simplified waypoints (x, y) [m], from the start to the exact goal.
        cells: the raw 8-connected grid path (cell indices), start to goal.
        cost: accumulated path cost (metres weighted by cell cost).
        expansions: A* nodes expanded.
    """

    waypoints: tuple[tuple[float, float], ...]
    cells: tuple[tuple[int, int], ...]
    cost: float
    expansions: int

    @property
    def length(self) -> float:
        """Length of the simplified path [m]."""
        w = np.asarray(self.waypoints)
        return float(np.sum(np.linalg.norm(np.diff(w, axis=0), axis=1))) if len(w) > 1 else 0.0


def dynamic_costs(
    cost_map: CostMap, obstacles: Sequence[Obstacle], params: PlannerParams = PlannerParams()
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """The cost and lethal grids with other robots added as inflated disks."""
    cost = cost_map.cost.copy()
    lethal = cost_map.lethal.copy()
    for obs in obstacles:
        d = np.hypot(cost_map.cx - obs.center[0], cost_map.cy - obs.center[1])
        r_lethal = obs.radius + cost_map.robot_radius + params.robot_margin
        lethal |= d <= r_lethal
        ring = (d > r_lethal) & (d <= r_lethal + params.clearance_ring)
        cost[ring] += params.clearance_cost
    return cost, lethal


def _segment_samples(cost_map: CostMap, a: FloatArray, b: FloatArray) -> tuple[
        NDArray[np.intp], NDArray[np.intp]]:
    """Cell indices (i, j) of points sampled every quarter cell along the segment a-b."""
    n = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / (0.25 * cost_map.resolution))))
    s = np.arange(n + 1) * (1.0 / n)
    r = cost_map.resolution
    i = ((a[0] - cost_map.x_min) / r + ((b[0] - a[0]) / r) * s).astype(np.intp)
    j = ((a[1] - cost_map.y_min) / r + ((b[1] - a[1]) / r) * s).astype(np.intp)
    np.minimum(np.maximum(i, 0, out=i), cost_map.nx - 1, out=i)
    np.minimum(np.maximum(j, 0, out=j), cost_map.ny - 1, out=j)
    return i, j


def _segment_cost(cost_map: CostMap, a: FloatArray, b: FloatArray, cost: FloatArray) -> float:
    """Cost of the straight segment a-b: cell cost integrated over its length."""
    si, sj = _segment_samples(cost_map, a, b)
    c = cost[si, sj]
    length = float(np.linalg.norm(b - a))
    if c.size == 1:
        return float(c[0]) * length
    return float(0.5 * (c[:-1] + c[1:]).sum()) * length / (c.size - 1)


def simplify_path(
    cost_map: CostMap,
    points: Sequence[Sequence[float]],
    cost: FloatArray,
    lethal: NDArray[np.bool_],
) -> list[FloatArray]:
    """Shortcut a dense path into few waypoints without making it costlier.

    From each kept point, jump to the farthest later point whose straight segment crosses no
    lethal cell (other than those of its own end points) and costs no more than the stretch
    of path it replaces (so a path that kept out of a zone is not shortcut through it, and one
    whose goal is in a zone still enters it late).
    """
    dense = np.array([np.asarray(p, dtype=float)[:2] for p in points])
    if len(dense) <= 2:
        return list(dense)
    # Path cost so far at every dense point (the A* edge model: length x mean cell cost).
    ci = np.clip(np.floor((dense[:, 0] - cost_map.x_min) / cost_map.resolution).astype(int),
                 0, cost_map.nx - 1)
    cj = np.clip(np.floor((dense[:, 1] - cost_map.y_min) / cost_map.resolution).astype(int),
                 0, cost_map.ny - 1)
    c = cost[ci, cj]
    steps = np.linalg.norm(np.diff(dense, axis=0), axis=1) * 0.5 * (c[:-1] + c[1:])
    cum_dense = np.concatenate([[0.0], np.cumsum(steps)])
    # Only direction changes can be waypoints.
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
    slack = 0.25 * cost_map.resolution
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        best = i + 1
        for j in range(len(pts) - 1, i + 1, -1):
            si, sj = _segment_samples(cost_map, pts[i], pts[j])
            bad = lethal[si, sj]
            if np.any(bad):
                ends = ((si == cells[i][0]) & (sj == cells[i][1])) | (
                    (si == cells[j][0]) & (sj == cells[j][1]))
                if np.any(bad & ~ends):
                    continue
            if _segment_cost(cost_map, pts[i], pts[j], cost) > \
                    (cum[j] - cum[i]) * (1 + 1e-6) + slack:
                continue
            best = j
            break
        out.append(pts[best])
        i = best
    return out


def _heuristic(
    cost_map: CostMap,
    goal: tuple[int, int],
    goal_xy: Sequence[float],
    step_cost: FloatArray,
    passable: NDArray[np.bool_],
    window: tuple[slice, slice],
) -> FloatArray:
    """Admissible A* heuristic for every cell: octile distance at the cheapest cell cost, plus
    the part of each goal zone's extra cost that any path must pay.

    A path ending at a goal inside zone z runs inside z for at least
    ``min(|n - goal|, d_z)``, with ``d_z`` the goal's distance to the zone's border, paying
    ``cost_z`` extra per metre there. Without this term the high cost of a goal zone makes
    plain A* flood most of the map.
    """
    res = cost_map.resolution
    wi, wj = window
    sub_ok = passable[wi, wj]
    min_cost = float(np.min(step_cost[wi, wj][sub_ok])) if np.any(sub_ok) else 1.0
    ii, jj = np.meshgrid(np.arange(wi.start, wi.stop), np.arange(wj.start, wj.stop),
                         indexing="ij")
    dx = np.abs(ii - goal[0])
    dy = np.abs(jj - goal[1])
    h = res * min_cost * (np.maximum(dx, dy) + (_SQRT2 - 1.0) * np.minimum(dx, dy))
    euclid = np.hypot(cost_map.cx[wi, wj] - goal_xy[0], cost_map.cy[wi, wj] - goal_xy[1])
    for zone in cost_map.zones:
        c, s = math.cos(zone.yaw), math.sin(zone.yaw)
        ddx, ddy = goal_xy[0] - zone.center[0], goal_xy[1] - zone.center[1]
        u, v = c * ddx + s * ddy, -s * ddx + c * ddy
        d_border = min(zone.half_extents[0] - abs(u), zone.half_extents[1] - abs(v))
        if d_border <= 0.0:
            continue
        # one cell of slack for the discretisation of the border
        h += zone.cost * np.maximum(np.minimum(euclid, d_border) - res, 0.0)
    return h


def _astar(
    cost_map: CostMap,
    step_cost: FloatArray,
    passable: NDArray[np.bool_],
    start: tuple[int, int],
    goal: tuple[int, int],
    goal_xy: Sequence[float],
    window: tuple[slice, slice],
    max_expansions: int,
    weight: float = 1.0,
) -> tuple[list[tuple[int, int]] | None, float, int]:
    """8-connected A* inside ``window``; returns (cells start..goal or None, cost, expansions).

    Raises:
        PlanningError: more than ``max_expansions`` expansions.
    """
    wi, wj = window
    i0, j0 = wi.start, wj.start
    nx, ny = wi.stop - wi.start, wj.stop - wj.start
    res = cost_map.resolution
    sc = step_cost[wi, wj].ravel().tolist()
    ok = passable[wi, wj].ravel().tolist()
    hl = (weight * _heuristic(cost_map, goal, goal_xy, step_cost, passable, window)).ravel().tolist()
    s_idx = (start[0] - i0) * ny + (start[1] - j0)
    g_idx = (goal[0] - i0) * ny + (goal[1] - j0)
    moves = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
             (-1, -1, _SQRT2), (-1, 1, _SQRT2), (1, -1, _SQRT2), (1, 1, _SQRT2)]
    g_cost = {s_idx: 0.0}
    parent = {s_idx: -1}
    closed = set()
    heap = [(hl[s_idx], 0.0, s_idx)]
    expansions = 0
    while heap:
        _, g, idx = heapq.heappop(heap)
        if idx in closed:
            continue
        closed.add(idx)
        if idx == g_idx:
            break
        expansions += 1
        if expansions > max_expansions:
            raise PlanningError(f"path planning gave up after {expansions} expansions")
        i, j = divmod(idx, ny)
        for di, dj, step in moves:
            ni, nj = i + di, j + dj
            if ni < 0 or nj < 0 or ni >= nx or nj >= ny:
                continue
            nidx = ni * ny + nj
            if not ok[nidx] or nidx in closed:
                continue
            if di and dj and not (ok[i * ny + nj] and ok[ni * ny + j]):
                continue  # no corner cutting
            ng = g + step * res * 0.5 * (sc[idx] + sc[nidx])
            if ng < g_cost.get(nidx, math.inf):
                g_cost[nidx] = ng
                parent[nidx] = idx
                heapq.heappush(heap, (ng + hl[nidx], ng, nidx))
    if g_idx not in closed:
        return None, math.inf, expansions
    chain = []
    idx = g_idx
    while idx != -1:
        a, b = divmod(idx, ny)
        chain.append((a + i0, b + j0))
        idx = parent[idx]
    chain.reverse()
    return chain, g_cost[g_idx], expansions


def plan_path(
    cost_map: CostMap,
    start_xy: Sequence[float],
    goal_xy: Sequence[float],
    obstacles: Sequence[Obstacle] = (),
    params: PlannerParams = PlannerParams(),
) -> Path:
    """Plan a path of the robot centre from ``start_xy`` to ``goal_xy`` [m].

    8-connected A* (octile heuristic, no corner cutting past lethal cells) on the static cost
    map plus the other robots, then :func:`simplify_path`. Zones only cost: a goal inside the
    cache or the build area is reached, entering the zone by its cheapest side.

    Raises:
        PlanningError: the start or goal is off the map, the goal lies inside an obstacle, or
            no path exists.
    """
    cost, lethal = dynamic_costs(cost_map, obstacles, params)
    start = cost_map.cell_of(start_xy)
    goal = cost_map.cell_of(goal_xy)
    if lethal[goal]:
        blockers = [o.name for o in obstacles
                    if math.hypot(goal_xy[0] - o.center[0], goal_xy[1] - o.center[1])
                    <= o.radius + cost_map.robot_radius + params.robot_margin]
        what = f" (blocked by {', '.join(blockers)})" if blockers else ""
        raise PlanningError(
            f"navigation goal ({goal_xy[0]:.3f}, {goal_xy[1]:.3f}) m lies in an obstacle{what}"
        )
    if lethal[start]:
        # Let the robot leave the obstacle it is in: lethal cells become expensive, not walls.
        step_cost = np.where(lethal, params.escape_cost + cost, cost)
        passable = np.ones_like(lethal)
    else:
        step_cost = cost
        passable = ~lethal
    # Search a window around start and goal first (paths rarely stray far), then the map.
    margin = int(math.ceil(params.window_margin / cost_map.resolution))
    nx, ny = cost_map.shape
    windows = [(slice(max(min(start[0], goal[0]) - margin, 0),
                      min(max(start[0], goal[0]) + margin + 1, nx)),
                slice(max(min(start[1], goal[1]) - margin, 0),
                      min(max(start[1], goal[1]) + margin + 1, ny)))]
    if windows[0] != (slice(0, nx), slice(0, ny)):
        windows.append((slice(0, nx), slice(0, ny)))
    found = None
    expansions = 0
    for window in windows:
        found, g_goal, n_exp = _astar(cost_map, step_cost, passable, start, goal, goal_xy,
                                      window, params.max_expansions - expansions,
                                      params.heuristic_weight)
        expansions += n_exp
        if found is not None:
            break
    if found is None:
        raise PlanningError(
            f"no path from ({start_xy[0]:.3f}, {start_xy[1]:.3f}) to "
            f"({goal_xy[0]:.3f}, {goal_xy[1]:.3f}) m"
        )
    chain = found
    pts = [np.asarray(start_xy, dtype=float)[:2]]
    pts += [cost_map.center_of(c) for c in chain[1:-1]]
    pts.append(np.asarray(goal_xy, dtype=float)[:2])
    lethal_for_los = lethal if not lethal[start] else np.zeros_like(lethal)
    simple = simplify_path(cost_map, pts, step_cost, lethal_for_los)
    return Path(
        waypoints=tuple((float(p[0]), float(p[1])) for p in simple),
        cells=tuple((int(a), int(b)) for a, b in chain),
        cost=float(g_goal),
        expansions=expansions,
    )


def truncate_polyline(
    waypoints: Sequence[Sequence[float]], length: float
) -> list[FloatArray]:
    """The first ``length`` [m] of a polyline."""
    w = [np.asarray(p, dtype=float)[:2] for p in waypoints]
    out = [w[0]]
    left = float(length)
    for a, b in zip(w[:-1], w[1:]):
        d = float(np.linalg.norm(b - a))
        if d >= left:
            out.append(a + (b - a) * (left / d if d > 0 else 0.0))
            return out
        out.append(b)
        left -= d
    return out


def path_blocked(
    cost_map: CostMap,
    waypoints: Sequence[Sequence[float]],
    obstacles: Sequence[Obstacle],
    params: PlannerParams = PlannerParams(),
) -> Obstacle | None:
    """The first obstacle whose inflated disk the polyline ``waypoints`` enters.

    The disk is shrunk by one grid cell (the planner's own discretisation). A path that starts
    inside a disk counts as blocked by it only if it goes deeper than where it starts (leaving
    an obstacle one is too close to is always allowed).
    """
    w = [np.asarray(p, dtype=float)[:2] for p in waypoints]
    if len(w) == 1:
        w = w * 2
    for obs in obstacles:
        c = np.asarray(obs.center, dtype=float)
        r = obs.radius + cost_map.robot_radius + params.robot_margin - cost_map.resolution
        d_start = float(np.linalg.norm(w[0] - c))
        limit = min(r, d_start - cost_map.resolution)
        for a, b in zip(w[:-1], w[1:]):
            ab = b - a
            denom = float(ab @ ab)
            s = 0.0 if denom == 0.0 else min(max(float((c - a) @ ab) / denom, 0.0), 1.0)
            if np.linalg.norm(a + s * ab - c) < limit:
                return obs
    return None


# --- controllers --------------------------------------------------------------------------


@dataclass(frozen=True)
class TrackerParams:
    """Gains of the trajectory tracker.

    Attributes:
        position_gain: proportional gain on the position error [1/s].
        yaw_gain: proportional gain on the yaw error [1/s].
    """

    position_gain: float = 1.5
    yaw_gain: float = 1.5


class TrajectoryTracker:
    """Follow a base trajectory: feed-forward velocity plus P feedback on the base fix.

    The fix is compared with the reference at the fix's capture time (it describes the past),
    and the correction is added to the feed-forward at the current time.
    Output: world-frame velocity (vx, vy, wz), saturated to the base limits.
    """

    def __init__(
        self,
        trajectory: BaseTrajectory,
        limits: BaseLimits = BaseLimits(),
        params: TrackerParams = TrackerParams(),
    ) -> None:
        self.trajectory = trajectory
        self.limits = limits
        self.params = params
        # the reference at the newest fix's capture time: the same for every control period
        # until the next fix (10 Hz fixes, 50 Hz control)
        self._ref_stamp: float | None = None
        self._ref_at_stamp: FloatArray | None = None

    def command(self, t: float, base_pose: ArrayLike | None, stamp: float | None) -> FloatArray:
        """Velocity command at time ``t`` [s] given the base fix ``base_pose`` (x, y, yaw) of
        capture time ``stamp`` [s] (``None``: feed-forward only)."""
        _, v_ref, _ = self.trajectory.sample(t)
        v = v_ref.copy()
        if base_pose is not None and stamp is not None:
            if stamp != self._ref_stamp or self._ref_at_stamp is None:
                self._ref_at_stamp = self.trajectory.sample(stamp)[0]
                self._ref_stamp = stamp
            p_ref = self._ref_at_stamp
            pose = np.asarray(base_pose, dtype=float)
            v[0] += self.params.position_gain * (p_ref[0] - pose[0])
            v[1] += self.params.position_gain * (p_ref[1] - pose[1])
            v[2] += self.params.yaw_gain * wrap_angle(p_ref[2] - pose[2])
        return saturate_velocity(v, self.limits)


@dataclass(frozen=True)
class PrecisionParams:
    """Parameters of the near-goal proportional controller (paper §VI-A).

    Attributes:
        position_gain: P gain on the arm marker's horizontal position error [1/s].
        yaw_gain: P gain on the base yaw error [1/s].
        position_tolerance: arrival tolerance on the arm marker position [m].
        yaw_tolerance: arrival tolerance on the base yaw [rad].
        settle_fixes: consecutive fresh fixes within tolerance needed to declare arrival.
        max_speed: speed cap of this controller [m/s] (below the base limit: it is a creep).
        extrapolate: dead-reckon the fix forward to the current time with the commanded
            velocities (the robot's own knowledge), which offsets the fix latency.
        timeout_s: time after which the controller gives up [s].
    """

    position_gain: float = 1.5
    yaw_gain: float = 1.5
    position_tolerance: float = 0.003
    yaw_tolerance: float = 0.01
    settle_fixes: int = 3
    max_speed: float = 0.2
    extrapolate: bool = True
    timeout_s: float = 20.0


class ControlStatus(enum.Enum):
    """State of a non-blocking base controller."""

    IDLE = "idle"
    TRACKING = "tracking"  #: following the global path
    FINE = "fine"  #: near-goal proportional control on the arm fix
    WAITING = "waiting"  #: path blocked or no path; braking, then retrying
    ARRIVED = "arrived"
    FAILED = "failed"


@dataclass
class CommandLog:
    """The world-frame velocity commands a controller issued, for dead reckoning.

    ``items`` are ``(t_k, v_k)``: from ``t_k`` on, ``v_k`` was commanded. Entries older than
    the last fix used are dropped as the log is queried.
    """

    items: list[tuple[float, FloatArray]] = field(default_factory=list)

    def add(self, t: float, v: ArrayLike) -> None:
        """Record that ``v`` (vx, vy, wz) is commanded from time ``t`` [s] on."""
        self.items.append((float(t), np.asarray(v, dtype=float).copy()))

    def since(self, stamp: float) -> list[tuple[float, FloatArray]]:
        """Commands in force from ``stamp`` [s] on (the one active at ``stamp`` first)."""
        k = 0
        for n, (tk, _) in enumerate(self.items):
            if tk <= stamp:
                k = n
        self.items = self.items[k:]
        return self.items

    def pose_estimate(self, fix: Fix, t: float) -> FloatArray:
        """The base pose (x, y, yaw) at ``t`` [s]: ``fix`` dead-reckoned with the commands."""
        return extrapolate_planar(fix.base_planar, fix.stamp, t, self.since(fix.stamp))


def body_command(v_world: ArrayLike, fix: Fix | None, t: float, log: CommandLog) -> FloatArray:
    """A world-frame command rotated into the robot's own frame (what
    ``world.RobotCommand.base_velocity`` takes), with the robot's yaw estimate at ``t`` [s]:
    its latest fix's yaw dead-reckoned with its own commanded yaw rate since the capture."""
    if fix is None:
        return np.zeros(3)  # no heading known yet: do not move
    yaw = float(log.pose_estimate(fix, t)[2])
    return world_to_body_velocity(v_world, yaw)


class PrecisionController:
    """Proportional feedback on the base velocity from the arm's localization fix.

    Drives the arm marker's horizontal position to ``arm_target_xy`` and the base yaw to
    ``yaw_target``. Between fixes it may dead-reckon with its own commands
    (``params.extrapolate``). Output: world-frame velocity (vx, vy, wz), saturated to
    ``min(params.max_speed, limits.max_linear_velocity)`` and the yaw-rate limit, and
    slew-limited to the base accelerations.

    Args:
        arm_target_xy: where the arm marker should be (x, y) [m], world frame.
        yaw_target: base heading to hold [rad].
        t_start: simulated time the controller takes over [s].
        limits: base limits.
        params: gains and tolerances.
        v_initial: the velocity command in force when it takes over (for a smooth handover).
    """

    def __init__(
        self,
        arm_target_xy: ArrayLike,
        yaw_target: float,
        t_start: float,
        limits: BaseLimits = BaseLimits(),
        params: PrecisionParams = PrecisionParams(),
        v_initial: ArrayLike | None = None,
    ) -> None:
        self.target = np.asarray(arm_target_xy, dtype=float)[:2].copy()
        self.yaw_target = float(yaw_target)
        self.t_start = float(t_start)
        self.limits = limits
        self.params = params
        self.status = ControlStatus.FINE
        self._v = np.zeros(3) if v_initial is None else np.asarray(v_initial, dtype=float).copy()
        self._t_last: float | None = None
        self._log = CommandLog()
        self._good = 0
        self._last_stamp: float | None = None
        self._creep = BaseLimits(
            max_linear_velocity=min(params.max_speed, limits.max_linear_velocity),
            max_angular_velocity=limits.max_angular_velocity,
        )
        self.error_xy = math.inf  #: last estimated arm-marker position error [m]
        self.error_yaw = math.inf  #: last estimated yaw error [rad]

    def step_body(self, t: float, fix: Fix | None) -> FloatArray:
        """:meth:`step`, with the command rotated into the robot's own frame
        (:func:`body_command`)."""
        return body_command(self.step(t, fix), fix, t, self._log)

    def step(self, t: float, fix: Fix | None) -> FloatArray:
        """World-frame velocity command at time ``t`` [s] given the latest delivered fix."""
        dt = 0.0 if self._t_last is None else float(t) - self._t_last
        self._t_last = float(t)
        if self.status in (ControlStatus.ARRIVED, ControlStatus.FAILED):
            self._v = slew_limit(np.zeros(3), self._v, dt, self.limits)
            self._log.add(t, self._v)
            return self._v.copy()
        if t - self.t_start > self.params.timeout_s:
            self.status = ControlStatus.FAILED
            self._v = slew_limit(np.zeros(3), self._v, dt, self.limits)
            self._log.add(t, self._v)
            return self._v.copy()
        if fix is None:
            v_des = np.zeros(3)
        else:
            est = np.array([fix.arm.position[0], fix.arm.position[1], fix.base.yaw])
            if self.params.extrapolate:
                est = extrapolate_planar(est, fix.stamp, t, self._log.since(fix.stamp))
            e = np.array([self.target[0] - est[0], self.target[1] - est[1],
                          wrap_angle(self.yaw_target - est[2])])
            self.error_xy = float(math.hypot(e[0], e[1]))
            self.error_yaw = abs(float(e[2]))
            if fix.stamp != self._last_stamp:
                self._last_stamp = fix.stamp
                raw = math.hypot(self.target[0] - fix.arm.position[0],
                                 self.target[1] - fix.arm.position[1])
                raw_yaw = abs(wrap_angle(self.yaw_target - fix.base.yaw))
                if raw <= self.params.position_tolerance and raw_yaw <= self.params.yaw_tolerance:
                    self._good += 1
                else:
                    self._good = 0
                if self._good >= self.params.settle_fixes:
                    self.status = ControlStatus.ARRIVED
                    self._v = slew_limit(np.zeros(3), self._v, dt, self.limits)
                    self._log.add(t, self._v)
                    return self._v.copy()
            v_des = np.array([self.params.position_gain * e[0], self.params.position_gain * e[1],
                              self.params.yaw_gain * e[2]])
            v_des = saturate_velocity(v_des, self._creep)
        self._v = slew_limit(v_des, self._v, dt, self.limits)
        self._log.add(t, self._v)
        return self._v.copy()


@dataclass(frozen=True)
class NavGoal:
    """Where to drive.

    Attributes:
        base_pose: goal base pose (x [m], y [m], yaw [rad]) in the world frame.
        arm_target_xy: where the arm marker must end up (x, y) [m] with the arm in the pose it
            will hold at the goal; if given, the precision controller servoes on the arm fix,
            otherwise on the base fix (its ``base_pose``).
    """

    base_pose: tuple[float, float, float]
    arm_target_xy: tuple[float, float] | None = None


@dataclass(frozen=True)
class NavigatorParams:
    """Parameters of the navigator state machine.

    Attributes:
        fine_distance: distance to the goal below which (or when the path trajectory ends)
            the precision controller takes over [m].
        replan_period: least time between replans when the path is blocked [s].
        blocked_timeout: time spent waiting for a free path before failing [s].
        lookahead: length of the remaining path a yielding robot watches for the blocker [m].
        horizon: how far ahead in time the own trajectory is checked against the other
            robots' predicted motion (constant velocity) [s].
        velocity_window: time span over which other robots' velocities are estimated from
            their successive positions [s].
        still_distance: a blocking robot that moved less than this over one replan period is
            taken as parked, and planned around even when it has the right of way [m].
        tracker: trajectory-tracker gains.
        precision: near-goal controller parameters.
        planner: global planner parameters.
    """

    fine_distance: float = 0.10
    replan_period: float = 1.0
    blocked_timeout: float = 30.0
    lookahead: float = 1.5
    horizon: float = 2.0
    velocity_window: float = 0.3
    still_distance: float = 0.02
    tracker: TrackerParams = TrackerParams()
    precision: PrecisionParams = PrecisionParams()
    planner: PlannerParams = PlannerParams()


@dataclass(frozen=True)
class NavObservation:
    """What the navigator sees at one control step.

    Attributes:
        t: simulated time [s].
        fix: the robot's own latest delivered localization fix (or ``None`` before the first).
        others: other robots as obstacles, at their poses as this robot knows them.
    """

    t: float
    fix: Fix | None
    others: Sequence[Obstacle] = ()


class Navigator:
    """Non-blocking navigation to a goal: plan, track, replan, fine-position.

    Call :meth:`step` once per control period with a :class:`NavObservation`; it returns the
    **world-frame** velocity command (vx, vy, wz) for the base actuators. Check :attr:`status`
    (``ARRIVED`` / ``FAILED``, with :attr:`failure` as the reason).

    Traffic rule: when, within the next ``horizon`` seconds of its trajectory, this robot would
    come closer to another robot (predicted at constant velocity, estimated from the positions
    it is given) than the planner's clearance, it brakes and waits (``WAITING``). Once stopped it replans around the
    others every ``replan_period`` if it has the right of way over the blocker (higher
    ``priority``, ties broken by the smaller name), or if the blocker has left the old path or
    is parked; otherwise it yields. A goal inside another robot's disk also waits. After
    ``blocked_timeout`` of waiting it fails.

    Args:
        cost_map: the static cost map.
        goal: where to go.
        limits: base limits.
        params: navigator parameters.
        name: this robot's name (for the right-of-way tie-break).
        priority: this robot's right of way (higher goes first).
    """

    def __init__(
        self,
        cost_map: CostMap,
        goal: NavGoal,
        limits: BaseLimits = BaseLimits(),
        params: NavigatorParams = NavigatorParams(),
        name: str = "",
        priority: float = 0.0,
    ) -> None:
        self.cost_map = cost_map
        self.goal = goal
        self.limits = limits
        self.params = params
        self.name = name
        self.priority = float(priority)
        self.status = ControlStatus.IDLE
        self.failure: str | None = None
        self.path: Path | None = None
        self.trajectory: BaseTrajectory | None = None
        self.n_plans = 0
        self._tracker: TrajectoryTracker | None = None
        self._fine: PrecisionController | None = None
        self._v = np.zeros(3)
        self._t_last: float | None = None
        self._t_blocked: float | None = None
        self._t_last_check = -math.inf
        self._blocker: Obstacle | None = None
        self._blocked_path: list[FloatArray] = []
        self._seen: dict[str, list[tuple[float, FloatArray]]] = {}
        self._log = CommandLog()
        self._last_check_key: tuple[object, ...] = ()
        #: look-ahead instants of the conflict check [s from now] (11 over the horizon)
        self._taus = np.linspace(0.0, self.params.horizon, 11)

    @property
    def fine_controller(self) -> PrecisionController | None:
        """The precision controller once it has taken over."""
        return self._fine

    def _yields_to(self, other: Obstacle) -> bool:
        if other.priority != self.priority:
            return other.priority > self.priority
        return other.name < self.name

    def _plan(self, t: float, pose: FloatArray, others: Sequence[Obstacle]) -> bool:
        """Plan a path and a rest-to-rest trajectory from ``pose`` (the robot is stopped)."""
        self.n_plans += 1
        gx, gy, gyaw = self.goal.base_pose
        try:
            path = plan_path(self.cost_map, pose[:2], (gx, gy), others, self.params.planner)
        except PlanningError as exc:
            self.failure = str(exc)
            return False
        self.path = path
        yaw_goal = unwrap_yaw(pose[2], gyaw)
        wps: list[tuple[float, ...]] = [tuple(w) for w in path.waypoints[1:-1]]
        wps.append((gx, gy, yaw_goal))
        self.trajectory = plan_base_trajectory(pose, wps, limits=self.limits, t_start=t)
        self._tracker = TrajectoryTracker(self.trajectory, self.limits, self.params.tracker)
        self.failure = None
        return True

    def _brake(self, dt: float) -> FloatArray:
        self._v = slew_limit(np.zeros(3), self._v, dt, self.limits)
        return self._v.copy()

    def _start_fine(self, t: float) -> None:
        g = self.goal
        if g.arm_target_xy is None:
            self._fine = _FineOnBase(g.base_pose[:2], g.base_pose[2], t, self.limits,
                                     self.params.precision, self._v)
        else:
            self._fine = PrecisionController(g.arm_target_xy, g.base_pose[2], t, self.limits,
                                             self.params.precision, self._v)
        self.status = ControlStatus.FINE

    def _wait(self, t: float, why: str, blocker: Obstacle | None, path: list[FloatArray]) -> None:
        self.status = ControlStatus.WAITING
        if self._t_blocked is None:
            self._t_blocked = t
        self._t_last_check = t
        self.failure = why
        self._blocker = blocker
        self._blocked_path = path

    def step_body(self, obs: NavObservation) -> FloatArray:
        """:meth:`step`, with the command rotated into the robot's own frame, as
        ``world.RobotCommand.base_velocity`` takes it (:func:`body_command`)."""
        return body_command(self.step(obs), obs.fix, obs.t, self._log)

    def step(self, obs: NavObservation) -> FloatArray:
        """World-frame velocity command (vx [m/s], vy [m/s], wz [rad/s]) for time ``obs.t``."""
        v = self._step(obs)
        self._log.add(obs.t, v)
        return v

    def _step(self, obs: NavObservation) -> FloatArray:
        t = float(obs.t)
        dt = 0.0 if self._t_last is None else t - self._t_last
        self._t_last = t
        fix = obs.fix
        if self.status in (ControlStatus.ARRIVED, ControlStatus.FAILED):
            return self._brake(dt)
        if self.status == ControlStatus.FINE:
            assert self._fine is not None
            self._v = self._fine.step(t, fix)
            if self._fine.status in (ControlStatus.ARRIVED, ControlStatus.FAILED):
                self.status = self._fine.status
                if self.status == ControlStatus.FAILED:
                    self.failure = (f"precision positioning timed out with error "
                                    f"{self._fine.error_xy * 1000:.1f} mm")
            return self._v.copy()
        if fix is None:
            return self._brake(dt)
        pose = fix.base_planar
        if self.status == ControlStatus.IDLE:
            if not self._plan(t, pose, obs.others):
                self._wait(t, self.failure or "no path", None, [])
                return self._brake(dt)
            self.status = ControlStatus.TRACKING
        if self.status == ControlStatus.WAITING:
            if not self._resume(t, pose, obs.others):
                assert self._t_blocked is not None
                if t - self._t_blocked > self.params.blocked_timeout:
                    self.status = ControlStatus.FAILED
                    self.failure = f"blocked for {t - self._t_blocked:.1f} s: {self.failure}"
                return self._brake(dt)
        # TRACKING
        assert self._tracker is not None and self.trajectory is not None
        gx, gy, _ = self.goal.base_pose
        if math.hypot(gx - pose[0], gy - pose[1]) < self.params.fine_distance or \
                self.trajectory.done(fix.stamp):
            self._start_fine(t)
            assert self._fine is not None
            self._v = self._fine.step(t, fix)
            return self._v.copy()
        if obs.others and self._others_changed(t, obs.others, fix.stamp):
            self._observe_others(t, obs.others)
            blocker = self._conflict(t, pose, obs.others)
            if blocker is not None:
                ahead = truncate_polyline(self._remaining_path(t, pose), self.params.lookahead)
                self._wait(t, f"path blocked by {blocker.name}", blocker, ahead)
                return self._brake(dt)
        v = self._tracker.command(t, pose, fix.stamp)
        self._v = slew_limit(v, self._v, dt, self.limits, factor=1.5)
        return self._v.copy()

    def _resume(self, t: float, pose: FloatArray, others: Sequence[Obstacle]) -> bool:
        """In WAITING: decide whether to replan now; True when tracking again."""
        stopped = math.hypot(self._v[0], self._v[1]) < 1e-3 and abs(self._v[2]) < 1e-3
        if not stopped or t - self._t_last_check < self.params.replan_period:
            return False
        self._t_last_check = t
        go = True
        if self._blocker is not None:
            now = next((o for o in others if o.name == self._blocker.name), None)
            if now is not None and self._yields_to(now):
                moved = math.hypot(now.center[0] - self._blocker.center[0],
                                   now.center[1] - self._blocker.center[1])
                still_on_path = path_blocked(self.cost_map, self._blocked_path, [now],
                                             self.params.planner) is not None
                go = moved < self.params.still_distance or not still_on_path
            self._blocker = now
        if not go or not self._plan(t, pose, others):
            return False
        self._observe_others(t, others)
        if self._conflict(t, pose, others) is not None:
            return False
        self.status = ControlStatus.TRACKING
        self._t_blocked = None
        self._blocker = None
        return True

    def _others_changed(self, t: float, others: Sequence[Obstacle], own_stamp: float) -> bool:
        """Whether to run the conflict check: at each new fix of this robot (10 Hz), when the
        set of other robots changes, or always when the others carry no stamps."""
        if any(o.stamp is None for o in others):
            return True
        key = (own_stamp,) + tuple(o.name for o in others)
        if key != self._last_check_key:
            self._last_check_key = key
            return True
        return False

    def _observe_others(self, t: float, others: Sequence[Obstacle]) -> None:
        """Record other robots' positions for velocity estimates."""
        for o in others:
            stamp = float(o.stamp) if o.stamp is not None else t
            hist = self._seen.setdefault(o.name, [])
            if not hist or stamp > hist[-1][0]:
                hist.append((stamp, np.asarray(o.center, dtype=float)))
            # keep one sample older than the window
            while len(hist) > 2 and hist[1][0] <= stamp - self.params.velocity_window:
                hist.pop(0)

    def _velocity_of(self, o: Obstacle) -> FloatArray:
        if o.velocity is not None:
            return np.asarray(o.velocity, dtype=float)
        hist = self._seen.get(o.name, [])
        if len(hist) < 2 or hist[-1][0] - hist[0][0] < 0.5 * self.params.velocity_window:
            return np.zeros(2)
        return (hist[-1][1] - hist[0][1]) / (hist[-1][0] - hist[0][0])

    def _conflict(self, t: float, pose: FloatArray, others: Sequence[Obstacle]) -> Obstacle | None:
        """The first robot this one would come too close to within the horizon, if any.

        The own motion is the reference trajectory (offset to the fix, so a lagging robot is
        checked where it is); the others move at their estimated velocities. Separating from
        a robot one is already too close to is never a conflict.
        """
        assert self.trajectory is not None
        taus = self._taus
        own = self.trajectory.positions(t + taus)
        own += (pose[:2] - own[0])[None, :]
        res = self.cost_map.resolution
        for o in others:
            c = np.asarray(o.center, dtype=float)
            v = self._velocity_of(o)
            pred = c[None, :] + taus[:, None] * v[None, :]
            d = np.linalg.norm(own - pred, axis=1)
            r = o.radius + self.cost_map.robot_radius + self.params.planner.robot_margin - res
            if (d < min(r, d[0] - res)).any():
                return o
        return None

    def _remaining_path(self, t: float, pose: FloatArray) -> list[FloatArray]:
        """The planned polyline from the current reference point on."""
        assert self.path is not None and self.trajectory is not None
        p_ref = self.trajectory.sample(t)[0][:2]
        w = [np.asarray(p, dtype=float) for p in self.path.waypoints]
        best, best_d = 0, math.inf
        for k in range(len(w) - 1):
            ab = w[k + 1] - w[k]
            den = float(ab @ ab)
            s = 0.0 if den == 0.0 else min(max(float((p_ref - w[k]) @ ab) / den, 0.0), 1.0)
            d = float(np.linalg.norm(w[k] + s * ab - p_ref))
            if d < best_d:
                best, best_d = k, d
        return [p_ref] + w[best + 1:]


class _FineOnBase(PrecisionController):
    """Precision control on the base fix instead of the arm fix (goal without an arm target)."""

    def step(self, t: float, fix: Fix | None) -> FloatArray:
        if fix is None:
            return super().step(t, None)
        swapped = Fix(fix.robot, fix.stamp, fix.arrival, fix.base, fix.base)
        return super().step(t, swapped)
