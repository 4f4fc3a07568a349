"""The site plan (:func:`plan_site`): where the build areas, the part cache and the robots are,
derived from the blueprint and the robot model.

1. **Work ring.** Every placement station a part may use (every heading of
   :mod:`youbotsim.site.reach`, without the arm check), with its approach and retreat poses,
   where the navigation map lets a robot stand: the *work points* ``W``. Whatever else stands
   on the site keeps clear of them.
2. **Build areas.** One per structure (parts whose footprints come within
   :data:`~youbotsim.site.reach.STRUCTURE_GAP` of each other): its least-area enclosing
   rectangle plus :data:`~youbotsim.physics.arena.BUILD_AREA_MARGIN`.
3. **Cache.** Where the blueprint's ``site:`` section puts it, else on the side of the site
   (south, north, east or west of the work points) where its centre is nearest the parts'
   centroid (ties in that order), its pick stations :data:`CACHE_CLEARANCE` beyond the
   farthest work point on that side.
4. **Homes.** The assembly robots' cells are the equal-mass partition
   (:func:`~youbotsim.scheduling.partition.partition`). Each robot, farthest task location
   first, gets the home nearest its cell's centroid among poses on rings around every
   structure, facing outward, with its handoff cell in front
   (:func:`~youbotsim.skills.handoff_geometry.cell_facing`) and one waiting pose per delivery
   robot behind the giver station, such that home, giver station and waiting poses keep
   :data:`HOME_CLEAR` from every work point, two robot radii plus 0.1 m from the cache's pick
   stations and from the other robots' homes, cells and waiting poses. A home on a flank of
   the line from the site to the cache costs less (:data:`SIDE_WEIGHT`): deliveries reach it
   without crossing the structure.
5. **Start poses.** The assembly robots in a row beyond everything on the side away from the
   cache, facing the site; the delivery robots in a row beyond the cache, facing it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.spatial import cKDTree

from youbotsim.blueprint import Blueprint
from youbotsim.errors import BlueprintError, ConfigError
from youbotsim.motion.planar import wrap_angle
from youbotsim.physics.arena import BUILD_AREA_MARGIN
from youbotsim.physics.cache import CACHE_PICK_REACH, cache_extent
from youbotsim.physics.team_config import BuildArea
from youbotsim.scheduling.partition import partition
from youbotsim.site.footprint import Rect, points_rects_distance, points_within
from youbotsim.site.reach import PART_CLEARANCE, PLACE_APPROACH, ReachRobot, SiteGeometry, map_cells
from youbotsim.skills.arm import outward_yaw
from youbotsim.skills.handoff_geometry import HandoffCell, cell_facing

BasePose = tuple[float, float, float]

#: the navigator keeps two robot radii plus this between robot centres [m]
NAV_MARGIN = 0.1
#: a home, giver station or waiting pose keeps two robot radii plus this from every work
#: point [m] (the navigator's margin plus 0.05 m for fix noise): a robot waiting at home must
#: not block another's placement approach or its retreat
HOME_EXTRA = 0.15
#: the cache's pick stations keep two robot radii plus this from every work point [m]: room
#: for a robot to pass between a placing robot and a picking one
CACHE_EXTRA = 0.4
#: weight of a home's side (0 on the flanks of the line to the cache, 1 facing or opposite
#: the cache) against its distance from the cell's centroid [m per unit]
SIDE_WEIGHT = 0.5
#: home candidates: rings this far out from each structure's rectangle [m] ...
RING_OFFSETS = tuple(0.5 + 0.1 * k for k in range(31))
#: ... sampled this often along the ring [m], or in :data:`RING_SAMPLES` points around a
#: larger structure
RING_STEP = 0.1
RING_SAMPLES = 160
#: delivery robots' waiting poses: this far behind the giver station [m] ...
WAIT_BACK = 0.75
#: ... and this far apart sideways [m]
WAIT_LATERAL = 1.2
#: distance between neighbouring start poses in a row, beyond two robot radii [m]
START_GAP = 0.2
#: the sides of the site a cache may take, as directions from the site. The island's rows run
#: east-west and are picked from the north and the south, so by default it lies south or
#: north of the site, one row of pick stations facing the structure (:data:`DEFAULT_CACHE_SIDES`;
#: ties go to the first); a blueprint's ``site.cache_side`` may choose east or west
CACHE_SIDES = {"south": (0.0, -1.0), "north": (0.0, 1.0), "east": (1.0, 0.0), "west": (-1.0, 0.0)}
DEFAULT_CACHE_SIDES = ("south", "north")


@dataclass(frozen=True)
class SitePlan:
    """Where everything is (fixed at deployment; every robot is told the same plan).

    Attributes:
        blueprint: the structure.
        geometry: its plan view (footprints, structures).
        build_areas: one per structure (the floor markings, the navigation map's zones).
        cache_center: (x, y) of the part cache island's centre [m].
        cache_half: the island's half extents (x, y) [m].
        homes: assembly robot -> home base pose (= the receiver station of its cell).
        cells: assembly robot -> its handoff cell.
        waits: (delivery robot, assembly robot) -> the delivery robot's waiting pose there.
        start_poses: robot -> start pose.
        work_points: (n x 2) the placement stations' drive points [m].
        robot: the assembly robots' reach model.
    """

    blueprint: Blueprint = field(repr=False)
    geometry: SiteGeometry = field(repr=False)
    build_areas: tuple[BuildArea, ...]
    cache_center: tuple[float, float]
    cache_half: tuple[float, float]
    homes: Mapping[str, BasePose]
    cells: Mapping[str, HandoffCell] = field(repr=False)
    waits: Mapping[tuple[str, str], BasePose]
    start_poses: Mapping[str, BasePose]
    work_points: np.ndarray = field(repr=False)
    robot: ReachRobot = field(repr=False)

    def points(self) -> list[tuple[float, float]]:
        """Every pose of the plan (x, y) [m]: homes, giver stations, waiting poses, start poses."""
        pts = [p[:2] for p in self.homes.values()] + [c.giver_station[:2] for c in self.cells.values()]
        pts += [p[:2] for p in self.waits.values()] + [p[:2] for p in self.start_poses.values()]
        return [(float(x), float(y)) for x, y in pts]

    def extent(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Plan-view box ((x_min, y_min), (x_max, y_max)) [m] around everything the team uses,
        robots' disks included."""
        pts = np.array(self.points() + [tuple(w) for w in self.work_points[:1]])
        c, h = np.asarray(self.cache_center), np.asarray(self.cache_half)
        reach = CACHE_PICK_REACH + float(self.robot.ik.geometry.j1_xy[0])
        k = np.array([c - h - (0.0, reach), c + h + (0.0, reach)])
        areas = np.concatenate([Rect(a.center, a.half_extents, a.yaw).corners() for a in self.build_areas])
        allp = np.concatenate([pts, k, areas, self.work_points])
        r = self.robot.radius
        lo, hi = allp.min(axis=0) - r, allp.max(axis=0) + r
        return (float(lo[0]), float(lo[1])), (float(hi[0]), float(hi[1]))


class _CellGeometry:
    """What :func:`cell_facing` reads of a robot: its parameters and joint 1's position."""

    def __init__(self, robot: ReachRobot) -> None:
        self.params = robot.params
        self.j1_xy = np.asarray(robot.ik.geometry.j1_xy, dtype=float)


def work_points(blueprint: Blueprint, geo: SiteGeometry, robot: ReachRobot) -> np.ndarray:
    """The work points ``W`` (module doc, step 1), n x 2 [m]."""
    p = robot.params
    d0 = p.place_reach + float(robot.ik.geometry.j1_xy[0])
    backs = np.array([0.0, PLACE_APPROACH, p.retreat_distance])
    pts = []
    for part in blueprint:
        size = blueprint.part_types[part.type].size
        yaw = part.pose.yaw
        c = np.asarray(part.pose.position[:2], dtype=float)
        axis = np.array([math.cos(yaw), math.sin(yaw)])
        grasps = [c + g * axis for g in (-p.handoff_grasp_offset, p.handoff_grasp_offset)] \
            if size[0] >= 4.0 * p.handoff_grasp_offset else [c]
        center = geo.center_of(part.id)
        for gp in grasps:
            heads = [outward_yaw(gp, center), outward_yaw(c, center)] + [yaw + k * 0.25 * math.pi for k in range(8)]
            for h in heads:
                u = np.array([math.cos(h), math.sin(h)])
                pts.append(gp[None, :] - (d0 + backs)[:, None] * u[None, :])
    allp = np.concatenate(pts) if pts else np.zeros((0, 2))
    rects = list(geo.rects.values())
    free = ~points_within(map_cells(allp), rects, PART_CLEARANCE)
    # keep a station's drive points only where the station itself is free
    free3 = free.reshape(-1, 3)
    keep = np.repeat(free3[:, 0], 3) & free
    return allp[keep] if keep.any() else allp[:0]


def _cache_keepout(center: Sequence[float], half: Sequence[float], robot: ReachRobot) -> Rect:
    """The rectangle of the cache island and its pick stations' centres."""
    reach = CACHE_PICK_REACH + float(robot.ik.geometry.j1_xy[0])
    return Rect((float(center[0]), float(center[1])), (float(half[0]), float(half[1]) + reach), 0.0)


def place_cache(blueprint: Blueprint, W: np.ndarray, geo: SiteGeometry, robot: ReachRobot,
                given: Sequence[float] | None = None, side: str | None = None) -> tuple[float, float]:
    """The cache island's centre (x, y) [m] (module doc, step 3).

    Raises:
        BlueprintError: a given centre leaves too little room (field ``site.cache_center``).
    """
    half = cache_extent(blueprint)
    reach = CACHE_PICK_REACH + float(robot.ik.geometry.j1_xy[0])
    clear = 2.0 * robot.radius + CACHE_EXTRA
    pts = W if len(W) else np.array([r.center for r in geo.rects.values()])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid = 0.5 * (lo + hi)
    centroid = np.mean([r.center for r in geo.rects.values()], axis=0)
    if given is not None:
        c = (float(given[0]), float(given[1]))
        k = _cache_keepout(c, half, robot)
        gap = float(points_rects_distance(pts, [k]).min()) if len(pts) else math.inf
        need = 2.0 * robot.radius + NAV_MARGIN
        if gap < need:
            raise BlueprintError(blueprint.source, None, "site.cache_center",
                                 f"the part cache at ({c[0]:.2f}, {c[1]:.2f}) m leaves {max(gap, 0.0):.2f} m between "
                                 f"its pick stations and the placement stations; keep {need:.2f} m")
        return c
    best: tuple[float, int, tuple[float, float]] | None = None
    for k, (name, (dx, dy)) in enumerate(CACHE_SIDES.items()):
        if name != side if side is not None else name not in DEFAULT_CACHE_SIDES:
            continue
        if dy:
            y = hi[1] + clear + reach + half[1] if dy > 0 else lo[1] - clear - reach - half[1]
            c = (float(mid[0]), float(y))
        else:
            x = hi[0] + clear + half[0] if dx > 0 else lo[0] - clear - half[0]
            c = (float(x), float(mid[1]))
        cost = round(math.hypot(c[0] - centroid[0], c[1] - centroid[1]), 6)
        if best is None or (cost, k) < best[:2]:
            best = (cost, k, c)
    assert best is not None
    return best[2]


def plan_site(
    blueprint: Blueprint,
    assembly: Sequence[str],
    delivery: Sequence[str],
    robot: ReachRobot | None = None,
    *,
    cache_center: Sequence[float] | None = None,
    start_poses: Sequence[BasePose] | None = None,
) -> SitePlan:
    """The site plan of ``blueprint`` for a team (module doc).

    Args:
        blueprint: the structure (its ``site`` section, if any, places the cache).
        assembly: the assembly robots' names.
        delivery: the delivery robots' names.
        robot: the assembly robots' reach model (default: the youBot, default parameters).
        cache_center: the cache island's centre (x, y) [m], when the scene already has one.
        start_poses: the robots' start poses (assembly robots first), when the scene already
            has them.

    Raises:
        ConfigError: no room for the cache or for a robot's home and cell.
    """
    robot = robot or ReachRobot.default()
    geo = SiteGeometry.of(blueprint)
    W = work_points(blueprint, geo, robot)
    areas = tuple(BuildArea(r.center, (r.half[0] + BUILD_AREA_MARGIN, r.half[1] + BUILD_AREA_MARGIN), r.yaw)
                  for r in geo.structures)
    spec = blueprint.site
    if cache_center is None:
        cache_center = place_cache(blueprint, W, geo, robot, spec.cache_center if spec else None,
                                   spec.cache_side if spec else None)
    c_xy = (float(cache_center[0]), float(cache_center[1]))
    half = cache_extent(blueprint)
    homes, cells, waits = _plan_homes(blueprint, geo, W, robot, assembly, delivery, c_xy, half)
    plan = SitePlan(blueprint, geo, areas, c_xy, half, homes, cells, waits, {}, W, robot)
    names = list(assembly) + list(delivery)
    if start_poses is not None:
        starts = dict(zip(names, (tuple(float(v) for v in p) for p in start_poses)))
    else:
        starts = _start_rows(plan, assembly, delivery)
    return SitePlan(blueprint, geo, areas, c_xy, half, homes, cells, waits, starts, W, robot)


def _ring_candidates(rect: Rect) -> tuple[np.ndarray, np.ndarray]:
    """Home candidates on rings around ``rect``: positions (n x 2) [m] and outward headings
    (n,) [rad], ring by ring from the inside out."""
    pos, head = [], []
    c, s = math.cos(rect.yaw), math.sin(rect.yaw)
    R = np.array([[c, -s], [s, c]])
    hx, hy = rect.half
    step = max(RING_STEP, 4.0 * (hx + hy) / RING_SAMPLES)
    for o in RING_OFFSETS:
        local, yaws = [], []
        for side, (n, length) in enumerate((((1, 0), 2 * hy), ((0, 1), 2 * hx), ((-1, 0), 2 * hy), ((0, -1), 2 * hx))):
            k = max(1, int(round(length / step)))
            t = (np.arange(k) + 0.5) / k - 0.5
            nx, ny = n
            tx, ty = -ny, nx
            px = nx * (hx + o) + tx * t * length if nx else tx * t * length
            py = ny * (hy + o) + ty * t * length if ny else ty * t * length
            local.append(np.stack([np.broadcast_to(px, t.shape), np.broadcast_to(py, t.shape)], axis=1))
            yaws.append(np.full(k, math.atan2(ny, nx)))
            # the corner arc after this side
            m = max(2, int(math.ceil(0.5 * math.pi * o / step)))
            a = math.atan2(ny, nx) + (np.arange(1, m) / m) * 0.5 * math.pi
            corner = np.array([np.sign(math.cos(a[len(a) // 2])) * hx, np.sign(math.sin(a[len(a) // 2])) * hy])
            local.append(corner[None, :] + o * np.stack([np.cos(a), np.sin(a)], axis=1))
            yaws.append(a)
        loc = np.concatenate(local)
        pos.append(loc @ R.T + np.asarray(rect.center))
        head.append(np.concatenate(yaws) + rect.yaw)
    return np.concatenate(pos), np.concatenate(head)


def _wait_layouts(n_del: int, radius: float) -> list[list[tuple[float, float]]]:
    """Ways to queue ``n_del`` delivery robots behind a giver station: per robot (back,
    sideways) [m]: centred, then all to one side, then all to the other. A lone delivery robot
    waits at the giver station itself."""
    out = []
    if n_del == 1:
        out.append([(0.0, 0.0)])
    else:
        clear = 2.0 * radius + HOME_EXTRA  # the middle one of an odd number queues far enough back
        centred = []
        for j in range(n_del):
            off = (j - 0.5 * (n_del - 1)) * WAIT_LATERAL
            centred.append((max(WAIT_BACK, math.sqrt(max(0.0, clear ** 2 - off ** 2))), off))
        out.append(centred)
    for sign in (1.0, -1.0):
        out.append([(WAIT_BACK, sign * (0.5 + j) * WAIT_LATERAL) for j in range(n_del)])
    return out


def _plan_homes(blueprint: Blueprint, geo: SiteGeometry, W: np.ndarray, robot: ReachRobot,
                assembly: Sequence[str], delivery: Sequence[str], cache_xy: tuple[float, float],
                cache_half: tuple[float, float]) -> tuple[dict[str, BasePose], dict[str, HandoffCell], dict[tuple[str, str], BasePose]]:
    """Homes, cells and waiting poses (module doc, step 4)."""
    part = partition(blueprint, list(assembly))
    site_c = np.mean([r.center for r in geo.rects.values()], axis=0)
    locs = {a: np.asarray(part.task_locations.get(a) or site_c, dtype=float) for a in assembly}
    to_cache = math.atan2(cache_xy[1] - site_c[1], cache_xy[0] - site_c[0])
    pos_l, head_l = zip(*(_ring_candidates(r) for r in geo.structures))
    pos, head = np.concatenate(pos_l), np.concatenate(head_l)
    ctx: Any = _CellGeometry(robot)
    d = robot.params.handoff_grasp_offset + robot.params.handoff_reach + float(robot.ik.geometry.j1_xy[0])
    u = np.stack([np.cos(head), np.sin(head)], axis=1)  # outward
    v = np.stack([-u[:, 1], u[:, 0]], axis=1)
    giver = pos + 2.0 * d * u
    r2 = 2.0 * robot.radius + NAV_MARGIN
    tree = cKDTree(W) if len(W) else None
    keep = _cache_keepout(cache_xy, cache_half, robot)
    # every candidate lies on a ring outside the structures' rectangles, which hold the parts
    rects = list(geo.structures)
    home_clear = 2.0 * robot.radius + HOME_EXTRA

    def ok(points: np.ndarray) -> np.ndarray:
        """Which rows of points (n x 2) keep clear of the work ring, the cache and the parts."""
        good = points_rects_distance(points, [keep]) >= r2
        good &= points_rects_distance(points, rects) >= PART_CLEARANCE + robot.radius
        if tree is not None:
            dist, _ = tree.query(points)
            good &= dist >= home_clear
        return good

    base_ok = ok(pos) & ok(giver)
    layouts = _wait_layouts(len(delivery), robot.radius)
    wait_pts = []
    layout_ok = []
    for lay in layouts:
        pts = [giver + back * u + off * v for back, off in lay]
        wait_pts.append(pts)
        layout_ok.append(np.all([ok(p) for p in pts], axis=0) if pts else np.ones(len(pos), bool))
    side_cost = np.abs(np.cos(head - to_cache))
    # ties (a symmetric site) go to the flank clockwise from the cache direction
    tie = np.round(np.angle(np.exp(1j * (head - to_cache))), 6)
    order = sorted(assembly, key=lambda a: (-round(float(np.linalg.norm(locs[a] - site_c)), 6), a))
    taken: list[np.ndarray] = []
    homes: dict[str, BasePose] = {}
    cells: dict[str, HandoffCell] = {}
    waits: dict[tuple[str, str], BasePose] = {}
    for a in order:
        cost = np.linalg.norm(pos - locs[a], axis=1) + SIDE_WEIGHT * side_cost
        choice = None
        for k in np.lexsort((np.arange(len(pos)), tie, np.round(cost, 3))):
            if not base_ok[k]:
                continue
            lay = next((j for j in range(len(layouts)) if layout_ok[j][k]), None)
            if lay is None:
                continue
            mine = np.array([pos[k], giver[k]] + [w[k] for w in wait_pts[lay]])
            if taken and np.min(np.linalg.norm(np.concatenate(taken)[:, None, :] - mine[None, :, :], axis=2)) < r2:
                continue
            choice = (k, lay, mine)
            break
        if choice is None:
            raise ConfigError(blueprint.source, "site",
                              f"no room for the home and handoff cell of assembly robot {a} around the structure")
        k, lay, mine = choice
        taken.append(mine)
        cell = cell_facing((float(pos[k, 0]), float(pos[k, 1])), float(head[k]), ctx)
        cells[a] = cell
        x, y, yaw = cell.receiver_station
        homes[a] = (x, y, wrap_angle(yaw))
        gyaw = cell.giver_station[2]
        for dname, w in zip(delivery, wait_pts[lay]):
            waits[(dname, a)] = (float(w[k, 0]), float(w[k, 1]), float(gyaw))
    return homes, cells, waits


def _start_rows(plan: SitePlan, assembly: Sequence[str], delivery: Sequence[str]) -> dict[str, BasePose]:
    """Start poses (module doc, step 5)."""
    r = plan.robot.radius
    spacing = 2.0 * r + START_GAP
    clear = 2.0 * r + NAV_MARGIN + START_GAP
    site_c = np.mean([rc.center for rc in plan.geometry.rects.values()], axis=0)
    c = np.asarray(plan.cache_center)
    to_cache = c - site_c
    n = float(np.linalg.norm(to_cache))
    e = to_cache / n if n > 1e-9 else np.array([0.0, -1.0])
    side = np.array([-e[1], e[0]])
    reach = CACHE_PICK_REACH + float(plan.robot.ik.geometry.j1_xy[0])
    h = np.asarray(plan.cache_half)
    cache_pts = np.array([c + (sx * h[0], sy * (h[1] + reach)) for sx in (-1, 1) for sy in (-1, 1)])
    pts = np.concatenate([np.array(plan.points()) if plan.points() else np.zeros((0, 2)), plan.work_points,
                          cache_pts, np.concatenate([Rect(a.center, a.half_extents, a.yaw).corners()
                                                     for a in plan.build_areas])])
    out: dict[str, BasePose] = {}
    for names, sign in ((assembly, -1.0), (delivery, 1.0)):
        dirn = sign * e
        depth = float(np.max(pts @ dirn)) + clear
        origin = site_c if sign < 0 else c
        across = float(origin @ side)
        yaw = math.atan2(-dirn[1], -dirn[0])
        per_row = 8
        for i, name in enumerate(names):
            row, col = divmod(i, per_row)
            in_row = min(per_row, len(names) - row * per_row)
            t = (col - 0.5 * (in_row - 1)) * spacing
            p = dirn * (depth + row * spacing) + side * (across + t)
            out[name] = (float(p[0]), float(p[1]), float(yaw))
    return out


__all__ = ["SitePlan", "place_cache", "plan_site", "work_points"]
