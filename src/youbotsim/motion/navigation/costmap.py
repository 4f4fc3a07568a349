"""The static cost map of the arena for the robot centre, and the obstacles on it.

- :class:`CostMap`: a 2-D grid over the arena. Cells carry a traversal cost (1 = free floor);
  zones such as the part cache and the build area add a high cost so that robots cross them
  only when their goal lies inside; clearance bands (:meth:`CostMap.add_clearance_band`) add
  cost near an obstacle kept out by less than the robot's radius; obstacles (inflated by the
  robot's radius) and the arena border are lethal.
- :func:`arena_cost_map`: that map for a team scene (the one the trials use).
- :class:`Obstacle`: a disk the robot centre keeps out of, e.g. another robot at its fix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from youbotsim.errors import ConfigError, PlanningError
from youbotsim.physics.localization import Fix
from youbotsim.physics.scene import TeamScene

FloatArray = NDArray[np.float64]

#: Default radius of a circle that covers a youBot footprint (0.570 x 0.360 m: half-diagonal
#: 0.337 m) with the arm tucked [m].
ROBOT_RADIUS = 0.35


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
        name: what it is (for error messages and the right-of-way tie-break).
        priority: right of way: a navigator yields to a higher one (ties: the smaller name).
        stamp: time the position is of [s] (for velocity estimates); ``None``: now.
        velocity: known velocity (vx, vy) [m/s]; ``None``: estimated from positions.
    """

    center: tuple[float, float]
    radius: float = ROBOT_RADIUS
    name: str = "obstacle"
    priority: float = 0.0
    stamp: float | None = None
    velocity: tuple[float, float] | None = None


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
        #: centre coordinates of the cells' rows (x, length nx) and columns (y, length ny)
        self.xs = self.x_min + (np.arange(self.nx) + 0.5) * resolution
        self.ys = self.y_min + (np.arange(self.ny) + 0.5) * resolution
        #: centre coordinates of every cell, shape (nx, ny): read-only broadcast views of
        #: ``xs`` and ``ys`` (no memory of their own: a site 190 m across has 15 million cells)
        self.cx = np.broadcast_to(self.xs[:, None], (self.nx, self.ny))
        self.cy = np.broadcast_to(self.ys[None, :], (self.nx, self.ny))
        #: traversal cost per metre of each cell (1 = free floor)
        self.cost = np.ones((self.nx, self.ny))
        #: cells the robot centre may never occupy
        self.lethal = np.zeros((self.nx, self.ny), dtype=bool)
        self.zones: list[Zone] = []
        r = self.robot_radius
        x_max = self.x_min + self.nx * resolution
        y_max = self.y_min + self.ny * resolution
        self.lethal |= ((self.xs < self.x_min + r) | (self.xs > x_max - r))[:, None]
        self.lethal |= ((self.ys < self.y_min + r) | (self.ys > y_max - r))[None, :]

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape (nx, ny)."""
        return (self.nx, self.ny)

    def box_cells(self, center: Sequence[float], radius: float) -> tuple[slice, slice] | None:
        """The cells (i, j slices) whose centres may lie within ``radius`` [m] of ``center``,
        one cell more on each side; ``None``: none of the map's; the whole map if a bound is not
        finite. A shape within ``radius`` of ``center`` is computed on these cells only: the
        cells outside are those the whole-map computation leaves unchanged."""
        r = self.resolution
        lo_x, hi_x = (center[0] - radius - self.x_min) / r, (center[0] + radius - self.x_min) / r
        lo_y, hi_y = (center[1] - radius - self.y_min) / r, (center[1] + radius - self.y_min) / r
        if not all(math.isfinite(v) for v in (lo_x, hi_x, lo_y, hi_y)):
            return slice(0, self.nx), slice(0, self.ny)
        i0, i1 = max(math.floor(lo_x) - 1, 0), min(math.ceil(hi_x) + 2, self.nx)
        j0, j1 = max(math.floor(lo_y) - 1, 0), min(math.ceil(hi_y) + 2, self.ny)
        if i0 >= i1 or j0 >= j1:
            return None
        return slice(i0, i1), slice(j0, j1)

    def _local(self, center: Sequence[float], yaw: float, cells: tuple[slice, slice]
               ) -> tuple[FloatArray, FloatArray]:
        """The centres of ``cells`` in the frame at ``center`` turned by ``yaw``."""
        c, s = math.cos(yaw), math.sin(yaw)
        bi, bj = cells
        dx = self.cx[bi, bj] - center[0]
        dy = self.cy[bi, bj] - center[1]
        return c * dx + s * dy, -s * dx + c * dy

    def _rect_cells(self, center: Sequence[float], half_extents: Sequence[float], grow: float
                    ) -> tuple[slice, slice] | None:
        """:meth:`box_cells` of a rectangle (any yaw) grown by ``grow`` [m]."""
        return self.box_cells(center, math.hypot(half_extents[0], half_extents[1]) + grow)

    def add_zone(self, zone: Zone) -> None:
        """Add a high-cost zone (costs add where zones overlap)."""
        if not (zone.cost >= 0.0 and math.isfinite(zone.cost)):
            raise ConfigError("CostMap.add_zone", zone.name, f"cost must be >= 0, got {zone.cost}")
        cells = self._rect_cells(zone.center, zone.half_extents, 0.0)
        if cells is not None:
            u, v = self._local(zone.center, zone.yaw, cells)
            inside = (np.abs(u) <= zone.half_extents[0]) & (np.abs(v) <= zone.half_extents[1])
            self.cost[cells][inside] += zone.cost
        self.zones.append(zone)

    def add_box_obstacle(
        self, center: Sequence[float], half_extents: Sequence[float], yaw: float = 0.0,
        inflate: float | None = None,
    ) -> None:
        """Mark a rectangle, grown by ``inflate`` [m] (default: the robot radius), as lethal."""
        grow = self.robot_radius if inflate is None else float(inflate)
        cells = self._rect_cells(center, half_extents, grow)
        if cells is None:
            return
        u, v = self._local(center, yaw, cells)
        du = np.maximum(np.abs(u) - half_extents[0], 0.0)
        dv = np.maximum(np.abs(v) - half_extents[1], 0.0)
        self.lethal[cells] |= np.hypot(du, dv) <= grow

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
        cells = self._rect_cells(center, (half_extents[0] + width, half_extents[1] + width), 0.0)
        if cells is None:
            return
        u, v = self._local(center, yaw, cells)
        inside = (np.abs(u) <= half_extents[0] + width) & (np.abs(v) <= half_extents[1] + width)
        self.cost[cells][inside] += cost

    def add_disk_obstacle(
        self, center: Sequence[float], radius: float, inflate: float | None = None
    ) -> None:
        """Mark a disk, grown by ``inflate`` [m] (default: the robot radius), as lethal."""
        grow = self.robot_radius if inflate is None else float(inflate)
        cells = self.box_cells(center, radius + grow)
        if cells is None:
            return
        bi, bj = cells
        self.lethal[bi, bj] |= np.hypot(self.cx[bi, bj] - center[0], self.cy[bi, bj] - center[1]) <= radius + grow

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


#: the cache and build-area zones of :func:`arena_cost_map` extend this far beyond their
#: footprints [m]
ARENA_ZONE_MARGIN = 0.3
#: paths that only pass the cache keep the robot centre this far beyond its covering circle
#: from the cache island's footprint [m] (see :func:`arena_cost_map`)
CACHE_PASSING_MARGIN = 0.05
#: extra cost per metre of the cache's passing band (the zone itself costs 50 /m)
CACHE_PASSING_COST = 100.0


def arena_cost_map(scene: TeamScene, resolution: float = 0.05, margin: float = 1.5,
                   points: Sequence[Sequence[float]] = ()) -> CostMap:
    """The static cost map of a team scene: the arena with high-cost zones at the cache and
    the build areas (robots enter them only when their goal lies inside), and a passing band
    around the cache island (:data:`CACHE_PASSING_MARGIN` beyond the covering circle) that
    paths leave as soon as they can.

    The cells lie on a lattice of pitch ``resolution`` through the world origin, so a plan
    made before the map (:mod:`youbotsim.site.reach`) knows which cells a pose falls in.
    Lethal keep-outs around the parts are the caller's (the team executor adds them).

    Args:
        scene: the team scene (its build areas, cache, start poses and robot geometry are used).
        resolution: cell size [m].
        margin: free floor around the start poses, the cache, the build areas and ``points`` [m].
        points: further (x, y) [m] the map must cover (e.g. the site plan's homes and cells).
    """
    xs: list[float] = []
    ys: list[float] = []
    for a in scene.build_areas:
        cs, sn = math.cos(a.yaw), math.sin(a.yaw)
        for u in (-a.half_extents[0], a.half_extents[0]):
            for v in (-a.half_extents[1], a.half_extents[1]):
                xs.append(a.center[0] + cs * u - sn * v)
                ys.append(a.center[1] + sn * u + cs * v)
    c, h = scene.cache.center, scene.cache.half_extents
    xs += [c[0] - h[0], c[0] + h[0]]
    ys += [c[1] - h[1], c[1] + h[1]]
    for x, y, _ in scene.start_poses:
        xs.append(x)
        ys.append(y)
    for p in points:
        xs.append(float(p[0]))
        ys.append(float(p[1]))
    x0 = math.floor((min(xs) - margin) / resolution) * resolution
    y0 = math.floor((min(ys) - margin) / resolution) * resolution
    cm = CostMap((x0, max(xs) + margin), (y0, max(ys) + margin),
                 resolution=resolution, robot_radius=scene.robot_geometry.radius)
    for k, a in enumerate(scene.build_areas):
        cm.add_zone(Zone("build_area", tuple(a.center), (a.half_extents[0] + ARENA_ZONE_MARGIN,
                                                         a.half_extents[1] + ARENA_ZONE_MARGIN), a.yaw))
    cm.add_zone(Zone("cache", tuple(c), (h[0] + ARENA_ZONE_MARGIN, h[1] + ARENA_ZONE_MARGIN)))
    # A team's keep-out around the cache is less than the covering circle (a pick station
    # faces its slot closer than the circle allows), and the zone's uniform cost gives a
    # passing path no reason to keep farther: the band does, while a station's goal inside
    # it is still reached, from straight out.
    cm.add_clearance_band(c, h, cm.robot_radius + CACHE_PASSING_MARGIN, CACHE_PASSING_COST)
    return cm
